// A project server as a background child process for end-to-end tests: started on a free
// loopback port, ready once that port accepts connections, stopped with SIGTERM (then
// SIGKILL after a grace period) when the object goes away. Its stdout and stderr go to a
// log file that a failing test can print.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace basintwin::testing {

// A TCP port on 127.0.0.1 that was free a moment ago (bound to port 0, then released).
int free_loopback_port();

// True once something accepts TCP connections on 127.0.0.1:port.
bool loopback_port_open(int port);

class ServerProcess {
 public:
  // Runs program with args (no shell); "{port}" in any argument is replaced by a free
  // loopback port (or by `port` when it is > 0: a server restarted where its clients
  // expect it). Waits until the port accepts connections; throws std::runtime_error
  // (with the log) when the process exits first or is not ready within `ready_timeout`.
  ServerProcess(const std::filesystem::path& program, std::vector<std::string> args,
                const std::filesystem::path& log_file,
                std::chrono::milliseconds ready_timeout = std::chrono::seconds(60), int port = 0);
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  int port() const { return port_; }
  // The child's process id while it runs (-1 after stop or kill_now).
  pid_t pid() const { return pid_; }
  // "127.0.0.1:<port>".
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  // SIGTERM, then SIGKILL after `grace`; returns the exit code (128 + signal when killed).
  // Idempotent: later calls return the first result.
  int stop(std::chrono::milliseconds grace = std::chrono::seconds(15));
  // kill -9 at once (no chance to drain or flush) and reap; returns 128 + 9, or the exit code
  // if the process had already ended. Idempotent like stop.
  int kill_now();
  // Everything the server printed so far.
  std::string log() const;
  // Waits (polling) until the log contains `text`; false after `timeout`. The server opens its
  // ports before it logs them, so a line about a port may come just after readiness.
  bool wait_for_log(std::string_view text,
                    std::chrono::milliseconds timeout = std::chrono::seconds(10)) const;

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  int exit_code_ = -1;
  std::filesystem::path log_file_;
};

}  // namespace basintwin::testing
