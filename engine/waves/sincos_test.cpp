// sincos_array against libm (glibc's sin and cos are correctly rounded in practice, < 1 ulp):
// random arguments over the phases the wave model meets (|k x - omega t| up to 1e3 rad in a
// basin run, 1e5 for long runs), arguments next to multiples of pi/2 (where the reduction
// cancels), exact zeros, huge arguments (libm fallback) and NaN/inf. Tolerance: 4e-16
// absolute (two units in the last place of values near 1); the identity sin^2 + cos^2 = 1
// to 4e-16.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "engine/waves/simd_kernels.hpp"
#include "engine/waves/sincos.hpp"

namespace {

using basintwin::waves::detail::sincos_array;

struct Result {
  std::vector<double> s, c;
};

Result run(const std::vector<double>& x) {
  Result r{std::vector<double>(x.size()), std::vector<double>(x.size())};
  sincos_array(x, r.s, r.c);
  return r;
}

void expect_libm(const std::vector<double>& x, double tolerance) {
  const Result r = run(x);
  double worst = 0.0, worst_x = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double e = std::max(std::abs(r.s[i] - std::sin(x[i])), std::abs(r.c[i] - std::cos(x[i])));
    if (e > worst) {
      worst = e;
      worst_x = x[i];
    }
    EXPECT_NEAR(r.s[i] * r.s[i] + r.c[i] * r.c[i], 1.0, 4e-16) << "x = " << x[i];
  }
  EXPECT_LE(worst, tolerance) << "worst at x = " << worst_x;
}

TEST(SincosArray, RandomPhasesAgreeWithLibm) {
  std::mt19937_64 rng(20261213);
  for (const double range : {1.0, 10.0, 1e3, 1e5}) {
    std::uniform_real_distribution<double> u(-range, range);
    std::vector<double> x(100003);  // not a multiple of 4: the tail is covered
    for (auto& v : x) v = u(rng);
    expect_libm(x, 4e-16);
  }
}

TEST(SincosArray, NextToMultiplesOfHalfPi) {
  std::vector<double> x;
  for (int q = -4000; q <= 4000; ++q) {
    const double m = q * (std::numbers::pi / 2);
    for (const double d : {0.0, 1e-12, -1e-12, 1e-6, -1e-6, 0.785398, -0.785398}) {
      x.push_back(m + d);
      x.push_back(std::nextafter(m + d, 1e300));
    }
  }
  expect_libm(x, 4e-16);
  // Near a zero of sine the error is relative, not only absolute: sin(q pi) for the double
  // nearest q pi is about 1.2e-16 q; the vector path must not return 0 or a sign flip there.
  const Result r = run({std::numbers::pi, 2 * std::numbers::pi, 1000 * std::numbers::pi});
  EXPECT_NEAR(r.s[0], std::sin(std::numbers::pi), 1e-30);
  EXPECT_NEAR(r.s[1] / std::sin(2 * std::numbers::pi), 1.0, 1e-12);
  EXPECT_NEAR(r.s[2] / std::sin(1000 * std::numbers::pi), 1.0, 1e-9);
}

TEST(SincosArray, ExactValuesHugeArgumentsAndNonFinite) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> x{0.0, 1e9, -1e9, 3e9, -1e15, 1e300, inf, -inf, nan, 0.5};
  const Result r = run(x);
  EXPECT_EQ(r.s[0], 0.0);
  EXPECT_EQ(r.c[0], 1.0);
  for (std::size_t i = 1; i <= 5; ++i) {  // 3e9 and beyond: the libm fallback, exactly
    EXPECT_NEAR(r.s[i], std::sin(x[i]), i <= 2 ? 1e-15 : 0.0) << x[i];
    EXPECT_NEAR(r.c[i], std::cos(x[i]), i <= 2 ? 1e-15 : 0.0) << x[i];
  }
  for (std::size_t i = 6; i <= 8; ++i) {
    EXPECT_TRUE(std::isnan(r.s[i]) && std::isnan(r.c[i])) << x[i];
  }
  // A huge neighbour does not change an ordinary element's result.
  EXPECT_EQ(r.s[9], run({0.5}).s[0]);
  EXPECT_EQ(r.c[9], run({0.5}).c[0]);
  EXPECT_TRUE(run({}).s.empty());
}

}  // namespace

// The division-free exponential of the depth profiles (simd_kernels.hpp, exp_avx2) against
// libm's exp (correctly rounded in practice): random arguments over [-700, 700] and over the
// profiles' range [-60, 0], small ones around 0 and the reduction's boundaries (odd multiples of
// ln 2 / 2). Tolerance: 2 units in the last place, relative (4.5e-16); the Taylor polynomial's
// truncation is 4e-18.
TEST(ExpAvx2, WithinTwoUnitsInTheLastPlaceOfLibm) {
  if (!basintwin::waves::detail::simd_kernels_available()) GTEST_SKIP() << "no AVX2 + FMA";
  std::mt19937_64 rng(20261222);
  std::vector<double> x;
  std::uniform_real_distribution<double> wide(-700.0, 700.0), profile(-60.0, 0.0),
      small(-1e-3, 1e-3);
  for (int i = 0; i < 20000; ++i) x.push_back(wide(rng));
  for (int i = 0; i < 20000; ++i) x.push_back(profile(rng));
  for (int i = 0; i < 2000; ++i) x.push_back(small(rng));
  for (int j = -1000; j <= 1000; j += 7) {
    const double b = (j + 0.5) * std::numbers::ln2;
    for (const double d : {-1e-12, 0.0, 1e-12}) x.push_back(b + d);
  }
  x.push_back(0.0);
  x.push_back(-0.0);
  x.push_back(-700.0);
  x.push_back(700.0);
  std::vector<double> y(x.size());
  basintwin::waves::detail::exp_avx2(x.data(), y.data(), x.size());
  double worst = 0.0, worst_x = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double e = std::abs(y[i] - std::exp(x[i])) / std::exp(x[i]);
    if (e > worst) {
      worst = e;
      worst_x = x[i];
    }
  }
  EXPECT_LE(worst, 4.5e-16) << "at x = " << worst_x;
  std::printf("exp_avx2: largest relative difference from libm %.3g at x = %.17g\n", worst,
              worst_x);
}
