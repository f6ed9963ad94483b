// Runs a project binary as a child process and captures what it prints, for tests that
// drive the real executables the way a user does.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <string>
#include <vector>

namespace basintwin::testing {

struct ProcessResult {
  int exit_code = -1;  // exit status, or 128 + signal number when killed by a signal
  std::string out;     // standard output
  std::string err;     // standard error
};

// Path of a binary in the build's bin/ folder (BASINTWIN_BIN_DIR, set by CTest).
std::filesystem::path project_binary(const std::string& name);

// Starts program with args (no shell) without waiting: stdin from /dev/null, stdout and
// stderr into log_file (truncated). Returns its pid; throws std::runtime_error if it cannot
// be started.
pid_t spawn_logged(const std::filesystem::path& program, const std::vector<std::string>& args,
                   const std::filesystem::path& log_file);

// Runs program with args (no shell), waits, and returns its exit code and output.
ProcessResult run_process(const std::filesystem::path& program,
                          const std::vector<std::string>& args);

}  // namespace basintwin::testing
