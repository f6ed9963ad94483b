// The basintwin-server binary starts, reports its version and refuses bad usage with a
// usage error rather than crashing.
#include <gtest/gtest.h>

#include "tests/testing/process.hpp"

namespace bt = basintwin::testing;

TEST(ServerBinary, PrintsVersion) {
  const auto result = bt::run_process(bt::project_binary("basintwin-server"), {"--version"});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("basintwin-server 0."), std::string::npos) << result.out;
}

TEST(ServerBinary, UnknownSubcommandIsAUsageError) {
  const auto result =
      bt::run_process(bt::project_binary("basintwin-server"), {"no-such-command"});
  EXPECT_NE(result.exit_code, 0);
  EXPECT_NE(result.exit_code, 128 + 11) << "crashed with SIGSEGV";
  EXPECT_FALSE(result.err.empty());
}

TEST(ServerBinary, SlurmOptionsWithoutTheSlurmExecutorAreRefused) {
  // A --slurm-* option on a local server would be silently ignored: refused, naming it.
  const auto result = bt::run_process(bt::project_binary("basintwin-server"),
                                      {"serve", "--data-dir", "/nonexistent/never-created",
                                       "--slurm-partition", "debug"});
  EXPECT_EQ(result.exit_code, 1) << result.err;
  EXPECT_NE(result.err.find("--slurm-partition = debug: only with --executor slurm (this "
                            "server's executor is local)"),
            std::string::npos)
      << result.err;
  const auto workers = bt::run_process(
      bt::project_binary("basintwin-server"),
      {"serve", "--data-dir", "/nonexistent/never-created", "--executor", "workers",
       "--slurm-cpus", "2"});
  EXPECT_NE(workers.err.find("--slurm-cpus = 2: only with --executor slurm"), std::string::npos)
      << workers.err;
}
