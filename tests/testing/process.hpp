// Runs a project binary as a child process and captures what it prints, for tests that
// drive the real executables the way a user does.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace basintwin::testing {

struct ProcessResult {
  int exit_code = -1;   // exit status, or 128 + signal number when killed by a signal
  std::string out;      // standard output
  std::string err;      // standard error
};

// Path of a binary in the build's bin/ folder (BASINTWIN_BIN_DIR, set by CTest).
std::filesystem::path project_binary(const std::string& name);

// Runs program with args (no shell), waits, and returns its exit code and output.
ProcessResult run_process(const std::filesystem::path& program,
                          const std::vector<std::string>& args);

}  // namespace basintwin::testing
