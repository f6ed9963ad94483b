// Linear resampling. Sources: linear interpolation reproduces any straight line exactly (to
// round-off, 1e-12 here); on the record's own grid it returns the stored samples bit for bit;
// outside the span it holds the end samples; between samples of a sinusoid its error is at
// most (dt^2 / 8) max|x''| (the linear interpolation error bound).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "engine/analysis/resample.hpp"

namespace ba = basintwin::analysis;

namespace {

std::vector<double> sampled(double start, double dt, int n, double (*f)(double)) {
  std::vector<double> x;
  for (int i = 0; i < n; ++i) x.push_back(f(start + i * dt));
  return x;
}

double line(double t) { return 0.25 - 1.5 * t; }
double wave(double t) { return std::sin(2.0 * std::numbers::pi * 0.5 * t); }

}  // namespace

TEST(Resample, AStraightLineIsReproducedOnAnyGrid) {
  const auto x = sampled(1.0, 0.01, 1001, line);  // 1 to 11 s at 100 Hz
  const auto y = ba::resample_linear({x, 1.0, 0.01}, 1.0025, 0.005, 1999);
  ASSERT_EQ(y.size(), 1999u);
  for (std::size_t i = 0; i < y.size(); ++i) {
    EXPECT_NEAR(y[i], line(1.0025 + i * 0.005), 1e-12) << i;
  }
}

TEST(Resample, OnTheRecordsOwnGridTheSamplesComeBackExactly) {
  const auto x = sampled(0.0, 0.005, 401, wave);
  // The same grid written with round-off (start + i dt computed in another order).
  const auto y = ba::resample_linear({x, 0.0, 0.005}, 0.0 + 1e-15, 0.005, 401);
  for (std::size_t i = 0; i < x.size(); ++i) EXPECT_EQ(y[i], x[i]) << i;
}

TEST(Resample, OutsideTheSpanTheEndSamplesHold) {
  const std::vector<double> x{2.0, 4.0, 8.0};
  EXPECT_EQ(ba::interpolate_linear({x, 1.0, 0.5}, -3.0), 2.0);
  EXPECT_EQ(ba::interpolate_linear({x, 1.0, 0.5}, 2.5), 8.0);
  EXPECT_DOUBLE_EQ(ba::interpolate_linear({x, 1.0, 0.5}, 1.75), 6.0);
  const std::vector<double> one{3.0};
  EXPECT_EQ(ba::interpolate_linear({one, 0.0, 0.1}, 5.0), 3.0);
  EXPECT_THROW(ba::interpolate_linear({std::vector<double>{}, 0.0, 0.1}, 0.0),
               std::invalid_argument);
}

TEST(Resample, BetweenSamplesTheErrorStaysWithinTheLinearInterpolationBound) {
  const double dt = 0.05;
  const auto x = sampled(0.0, dt, 201, wave);
  const double omega = 2.0 * std::numbers::pi * 0.5;
  const double bound = dt * dt / 8.0 * omega * omega;  // max|x''| = omega^2
  double worst = 0.0;
  const auto y = ba::resample_linear({x, 0.0, dt}, 0.013, 0.0071, 1400);
  for (std::size_t i = 0; i < y.size(); ++i) {
    worst = std::max(worst, std::abs(y[i] - wave(0.013 + i * 0.0071)));
  }
  EXPECT_LE(worst, bound * (1.0 + 1e-9));
  EXPECT_GT(worst, 0.2 * bound);  // the bound is not loose by orders: this is interpolation
}
