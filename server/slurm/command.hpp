// Runs an external command (sbatch, squeue, scontrol, scancel) as a child process from an
// argument vector: no shell, so nothing in an argument is ever interpreted. Safe to call
// from any thread of the server (posix_spawn, close-on-exec pipes), bounded by a timeout
// after which the child's process group is killed.
#pragma once

#include <chrono>
#include <string>
#include <vector>

namespace basintwin::server::slurm {

struct CommandResult {
  // Exit status; 128 + signal number when the child died of a signal; 127 when it could not
  // be started (the reason is in err).
  int exit_code = -1;
  std::string out;
  std::string err;
  bool timed_out = false;

  bool ok() const { return exit_code == 0 && !timed_out; }
};

struct CommandOptions {
  // Wall-time limit; past it the child's process group gets SIGKILL and timed_out is set.
  std::chrono::milliseconds timeout{std::chrono::seconds(30)};
  // Written to the child's standard input, which is then closed (empty: /dev/null).
  std::string stdin_data = {};
};

// argv[0] is looked up on PATH when it has no '/'. Never throws for a failing command; throws
// std::invalid_argument for an empty argv and std::system_error when pipes cannot be made.
CommandResult run_command(const std::vector<std::string>& argv, const CommandOptions& options = {});

// "sbatch --parsable -p x" style rendering for messages and logs (arguments with spaces or
// quotes are single-quoted). For humans only: it is never executed.
std::string describe_command(const std::vector<std::string>& argv);

}  // namespace basintwin::server::slurm
