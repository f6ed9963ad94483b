// Floating-point closeness for tests: relative tolerance with an absolute fallback, and
// element-wise closeness of arrays that reports the worst element and fails on NaN/Inf.
#pragma once

#include <gtest/gtest.h>

#include <span>
#include <string>
#include <vector>

namespace basintwin::testing {

// Tolerances of a comparison |actual - expected| <= max(rel * |expected|, abs).
struct Tolerance {
  double rel = 1e-12;  // relative tolerance [-]
  double abs = 0.0;    // absolute fallback, in the unit of the compared quantity
};

// True when actual is within the tolerance of expected; NaN and Inf never are.
bool is_close(double actual, double expected, Tolerance tol);

// gtest predicate: on failure says the values, their difference and the tolerance.
::testing::AssertionResult IsClose(double actual, double expected, Tolerance tol);

// Element-wise closeness; the absolute fallback may be scaled to the range of expected
// (OpenFAST-style regression tolerance) with abs_of_range > 0. Fails on a length
// mismatch, and on NaN or Inf in either array, naming the first bad index.
struct ArrayTolerance {
  double rel = 1e-12;         // relative tolerance [-]
  double abs = 0.0;           // absolute tolerance [unit of the data]
  double abs_of_range = 0.0;  // extra absolute tolerance as a fraction of max-min of expected
};
::testing::AssertionResult ArraysClose(std::span<const double> actual,
                                       std::span<const double> expected, ArrayTolerance tol);

}  // namespace basintwin::testing

// EXPECT_CLOSE(actual, expected, rel, abs)
#define EXPECT_CLOSE(actual, expected, rel_tol, abs_tol) \
  EXPECT_TRUE(::basintwin::testing::IsClose((actual), (expected), {(rel_tol), (abs_tol)}))
#define ASSERT_CLOSE(actual, expected, rel_tol, abs_tol) \
  ASSERT_TRUE(::basintwin::testing::IsClose((actual), (expected), {(rel_tol), (abs_tol)}))
