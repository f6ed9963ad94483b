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
