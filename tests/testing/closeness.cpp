#include "tests/testing/closeness.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace basintwin::testing {

bool is_close(double actual, double expected, Tolerance tol) {
  if (!std::isfinite(actual) || !std::isfinite(expected)) return false;
  const double allowed = std::max(tol.rel * std::abs(expected), tol.abs);
  return std::abs(actual - expected) <= allowed;
}

::testing::AssertionResult IsClose(double actual, double expected, Tolerance tol) {
  if (is_close(actual, expected, tol)) return ::testing::AssertionSuccess();
  std::ostringstream out;
  out.precision(17);
  out << "actual " << actual << " vs expected " << expected << ": difference "
      << std::abs(actual - expected) << " exceeds max(rel " << tol.rel << " * |expected|, abs "
      << tol.abs << ") = " << std::max(tol.rel * std::abs(expected), tol.abs);
  return ::testing::AssertionFailure() << out.str();
}

::testing::AssertionResult ArraysClose(std::span<const double> actual,
                                       std::span<const double> expected, ArrayTolerance tol) {
  if (actual.size() != expected.size()) {
    return ::testing::AssertionFailure() << "length mismatch: actual has " << actual.size()
                                         << " elements, expected " << expected.size();
  }
  double range = 0.0;
  if (!expected.empty()) {
    const auto [lo, hi] = std::minmax_element(expected.begin(), expected.end());
    range = *hi - *lo;
  }
  const double abs_allowed = tol.abs + tol.abs_of_range * range;
  std::size_t worst = 0;
  double worst_excess = 0.0;
  std::size_t failures = 0;
  for (std::size_t i = 0; i < actual.size(); ++i) {
    if (!std::isfinite(actual[i]) || !std::isfinite(expected[i])) {
      return ::testing::AssertionFailure() << "non-finite value at index " << i << ": actual "
                                           << actual[i] << ", expected " << expected[i];
    }
    const double allowed = std::max(tol.rel * std::abs(expected[i]), abs_allowed);
    const double excess = std::abs(actual[i] - expected[i]) - allowed;
    if (excess > 0.0) {
      ++failures;
      if (excess > worst_excess) {
        worst_excess = excess;
        worst = i;
      }
    }
  }
  if (failures == 0) return ::testing::AssertionSuccess();
  std::ostringstream out;
  out.precision(17);
  out << failures << " of " << actual.size() << " elements differ; worst at index " << worst
      << ": actual " << actual[worst] << ", expected " << expected[worst] << " (rel " << tol.rel
      << ", abs " << abs_allowed << ")";
  return ::testing::AssertionFailure() << out.str();
}

}  // namespace basintwin::testing
