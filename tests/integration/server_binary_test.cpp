// The basintwin-server binary starts, reports its version (the project's, exactly), lists
// its subcommands in --help, and refuses bad usage with CLI11's usage exit code and a pointer
// to --help rather than crashing or running anything.
#include <gtest/gtest.h>

#include "tests/testing/process.hpp"

namespace bt = basintwin::testing;

TEST(ServerBinary, PrintsVersion) {
  const auto result = bt::run_process(bt::project_binary("basintwin-server"), {"--version"});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_EQ(result.out, "basintwin-server " BASINTWIN_EXPECTED_VERSION "\n");  // CMake's
}

TEST(ServerBinary, HelpListsEverySubcommand) {
  const auto result = bt::run_process(bt::project_binary("basintwin-server"), {"--help"});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("Usage: "), std::string::npos) << result.out;
  for (const char* command :
       {"serve", "worker", "cases", "simulate", "decompose", "mooring-stiffness", "calibrate"}) {
    EXPECT_NE(result.out.find(std::string("\n  ") + command + " "), std::string::npos)
        << command << " missing from:\n"
        << result.out;
  }
}

TEST(ServerBinary, UnknownSubcommandIsAUsageError) {
  const auto result = bt::run_process(bt::project_binary("basintwin-server"), {"no-such-command"});
  // CLI11's RequiredError (a subcommand is required; the word matches none): exit 106.
  constexpr int kCli11RequiredError = 106;
  EXPECT_EQ(result.exit_code, kCli11RequiredError) << result.err;
  EXPECT_EQ(result.out, "");
  EXPECT_NE(result.err.find("A subcommand is required"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("Run with --help for more information."), std::string::npos)
      << result.err;
}

TEST(ServerBinary, SlurmOptionsWithoutTheSlurmExecutorAreRefused) {
  // A --slurm-* option on a local server would be silently ignored: refused, naming it.
  const auto result = bt::run_process(
      bt::project_binary("basintwin-server"),
      {"serve", "--data-dir", "/nonexistent/never-created", "--slurm-partition", "debug"});
  EXPECT_EQ(result.exit_code, 1) << result.err;
  EXPECT_NE(result.err.find("--slurm-partition = debug: only with --executor slurm (this "
                            "server's executor is local)"),
            std::string::npos)
      << result.err;
  const auto workers = bt::run_process(bt::project_binary("basintwin-server"),
                                       {"serve", "--data-dir", "/nonexistent/never-created",
                                        "--executor", "workers", "--slurm-cpus", "2"});
  EXPECT_NE(workers.err.find("--slurm-cpus = 2: only with --executor slurm"), std::string::npos)
      << workers.err;
}
