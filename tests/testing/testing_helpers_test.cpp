// Tests of the shared test helpers themselves: a helper that cannot fail would make every
// test using it meaningless, so each check here is exercised on both sides.
#include <cmath>
#include <fstream>
#include <limits>
#include <vector>

#include "tests/testing/closeness.hpp"
#include "tests/testing/temp_dir.hpp"

namespace bt = basintwin::testing;

TEST(IsClose, RelativeAndAbsoluteBounds) {
  EXPECT_TRUE(bt::is_close(1.0 + 1e-13, 1.0, {1e-12, 0.0}));
  EXPECT_FALSE(bt::is_close(1.0 + 1e-11, 1.0, {1e-12, 0.0}));
  // Absolute fallback near zero, where a relative tolerance means nothing.
  EXPECT_TRUE(bt::is_close(1e-10, 0.0, {1e-6, 1e-9}));
  EXPECT_FALSE(bt::is_close(1e-8, 0.0, {1e-6, 1e-9}));
}

TEST(IsClose, NonFiniteNeverClose) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(bt::is_close(nan, nan, {1.0, 1.0}));
  EXPECT_FALSE(bt::is_close(inf, inf, {1.0, 1.0}));
  EXPECT_FALSE(bt::IsClose(nan, 0.0, {1.0, 1.0}));
}

TEST(ArraysClose, DetectsLengthNanAndWorstElement) {
  const std::vector<double> expected{0.0, 1.0, 2.0};
  EXPECT_TRUE(bt::ArraysClose(std::vector<double>{0.0, 1.0, 2.0}, expected, {}));
  EXPECT_FALSE(bt::ArraysClose(std::vector<double>{0.0, 1.0}, expected, {}));
  EXPECT_FALSE(bt::ArraysClose(std::vector<double>{0.0, std::nan(""), 2.0}, expected, {}));
  const auto off = bt::ArraysClose(std::vector<double>{0.0, 1.5, 2.0}, expected, {1e-3, 0.0});
  EXPECT_FALSE(off);
  EXPECT_NE(std::string(off.message()).find("index 1"), std::string::npos) << off.message();
  // Range-scaled absolute tolerance: 1 % of the range 2.0 admits an error of 0.02.
  EXPECT_TRUE(bt::ArraysClose(std::vector<double>{0.015, 1.0, 2.0}, expected, {0.0, 0.0, 0.01}));
  EXPECT_FALSE(bt::ArraysClose(std::vector<double>{0.025, 1.0, 2.0}, expected, {0.0, 0.0, 0.01}));
}

TEST(TempDir, CreatedAndRemoved) {
  std::filesystem::path where;
  {
    bt::TempDir dir;
    where = dir.path();
    ASSERT_TRUE(std::filesystem::is_directory(where));
    std::ofstream(dir / "file.txt") << "data";
    ASSERT_TRUE(std::filesystem::exists(dir / "file.txt"));
  }
  if (std::getenv("BASINTWIN_KEEP_TEST_DIRS") == nullptr) {
    EXPECT_FALSE(std::filesystem::exists(where));
  }
}
