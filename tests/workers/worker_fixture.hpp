// Shared by the worker tests: a `worker` child process (started, signalled, killed with
// SIGKILL, waited for with a deadline), and a fixture holding a server process with gRPC
// stubs for Runs and WorkerService and bounded waits on run states.
#pragma once

#include <fcntl.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <fstream>
#include <functional>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "basintwin/v1/runs.grpc.pb.h"
#include "basintwin/v1/worker.grpc.pb.h"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"
#include "tests/testing/temp_dir.hpp"

extern char** environ;

namespace basintwin::testing {

namespace v1 = basintwin::v1;
using namespace std::chrono_literals;

class WorkerProcess {
 public:
  WorkerProcess(const std::filesystem::path& program, std::vector<std::string> args,
                std::filesystem::path log_file)
      // pid_ is declared (so initialised) before log_file_: spawn from the argument.
      : pid_(spawn_logged(program, args, log_file)), log_file_(std::move(log_file)) {}
  ~WorkerProcess() { kill_now(); }
  WorkerProcess(const WorkerProcess&) = delete;
  WorkerProcess& operator=(const WorkerProcess&) = delete;

  // The exit code (128 + signal when killed) once the process ended within `timeout`.
  std::optional<int> wait_for(std::chrono::milliseconds timeout) {
    if (pid_ <= 0) return exit_code_;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      int status = 0;
      const pid_t done = ::waitpid(pid_, &status, WNOHANG);
      if (done == pid_) {
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        pid_ = -1;
        return exit_code_;
      }
      if (std::chrono::steady_clock::now() > deadline) return std::nullopt;
      std::this_thread::sleep_for(20ms);
    }
  }
  void signal(int number) {
    if (pid_ > 0) ::kill(pid_, number);
  }
  int kill_now() {
    if (pid_ <= 0) return exit_code_;
    ::kill(pid_, SIGKILL);
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    pid_ = -1;
    return exit_code_;
  }
  std::string log() const {
    std::ifstream in(log_file_);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }
  // Run ids in the log's "run N SUCCEEDED" lines.
  std::vector<std::int64_t> succeeded_runs() const {
    std::vector<std::int64_t> ids;
    const std::string text = log();
    const std::regex line("worker: run ([0-9]+) SUCCEEDED");
    for (auto it = std::sregex_iterator(text.begin(), text.end(), line);
         it != std::sregex_iterator(); ++it) {
      ids.push_back(std::stoll((*it)[1]));
    }
    return ids;
  }

 private:
  pid_t pid_ = -1;
  int exit_code_ = -1;
  std::filesystem::path log_file_;
};

class WorkerFixture : public TempDirTest {
 protected:
  void TearDown() override {
    if (HasFailure() && server_) std::cerr << "server log:\n" << server_->log();
    for (const auto& worker : workers_) {
      if (HasFailure()) std::cerr << "worker log:\n" << worker->log();
    }
    workers_.clear();
    if (server_) server_->stop(5s);
  }

  // Starts (or restarts, on `port`) the server `program` with --executor workers.
  void start_server(const std::string& program, std::vector<std::string> extra = {}, int port = 0,
                    const std::string& log_name = "server.log") {
    std::vector<std::string> args{
        "serve",         "--data-dir",       (temp_path() / "data").string(),
        "--grpc-listen", "127.0.0.1:{port}", "--executor",
        "workers"};
    args.insert(args.end(), extra.begin(), extra.end());
    server_ = std::make_unique<ServerProcess>(project_binary(program), args, temp_path() / log_name,
                                              60s, port);
    channel_ = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
    runs_ = v1::Runs::NewStub(channel_);
    worker_stub_ = v1::WorkerService::NewStub(channel_);
  }

  WorkerProcess& start_worker(const std::string& program, std::vector<std::string> args) {
    std::vector<std::string> all{"worker", "--server", server_->address()};
    all.insert(all.end(), args.begin(), args.end());
    const auto log = temp_path() / ("worker" + std::to_string(workers_.size()) + ".log");
    workers_.push_back(std::make_unique<WorkerProcess>(project_binary(program), all, log));
    return *workers_.back();
  }

  std::unique_ptr<grpc::ClientContext> context(std::chrono::seconds deadline = 30s) {
    auto c = std::make_unique<grpc::ClientContext>();
    c->set_deadline(std::chrono::system_clock::now() + deadline);
    if (!token_.empty()) c->AddMetadata("authorization", "Bearer " + token_);
    return c;
  }

  v1::Run get_run(std::int64_t id) {
    v1::GetRunRequest request;
    request.set_run_id(id);
    v1::Run run;
    const auto status = runs_->GetRun(context().get(), request, &run);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return run;
  }

  // Polls the run until `done` holds or `timeout` passes; returns the last record.
  v1::Run wait_for_run(std::int64_t id, const std::function<bool(const v1::Run&)>& done,
                       std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    v1::Run run = get_run(id);
    while (!done(run) && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(50ms);
      run = get_run(id);
    }
    return run;
  }
  v1::Run wait_for_state(std::int64_t id, v1::RunState state, std::chrono::milliseconds timeout) {
    return wait_for_run(
        id, [state](const v1::Run& run) { return run.state() == state; }, timeout);
  }

  v1::SubmitResponse submit_run(const std::string& spec_json) {
    v1::SubmitRunRequest request;
    request.set_spec_json(spec_json);
    request.set_fresh(true);
    v1::SubmitResponse response;
    const auto status = runs_->SubmitRun(context().get(), request, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response;
  }

  std::unique_ptr<ServerProcess> server_;
  std::string token_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Runs::Stub> runs_;
  std::unique_ptr<v1::WorkerService::Stub> worker_stub_;
  std::vector<std::unique_ptr<WorkerProcess>> workers_;
};

}  // namespace basintwin::testing
