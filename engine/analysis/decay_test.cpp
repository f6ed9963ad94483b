// Decay analysis on a numerically integrated oscillator
//   x'' + 2 zeta0 omega_n x' + c |x'| x' + omega_n^2 x = 0   (RK4, dt = 1e-3 s, output 200 Hz).
// Sources: linear viscous damping has the exact half-cycle decrement pi zeta / sqrt(1 - zeta^2)
// and damped period T_n / sqrt(1 - zeta^2); for quadratic damping the energy-equivalent
// linear ratio at amplitude X is zeta_eq = zeta0 + (4 / (3 pi)) c X (equal dissipation over
// a cycle; e.g. Faltinsen 1990, Journee & Massie 2001).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "engine/analysis/decay.hpp"
#include "tests/testing/closeness.hpp"

namespace ba = basintwin::analysis;
using std::numbers::pi;

namespace {

constexpr double kOutputDt = 0.005;

std::vector<double> oscillator(double zeta0, double c, double period, double x0, double duration,
                               double offset = 0.0) {
  const double wn = 2 * pi / period;
  const double h = 1e-3;
  const int sub = static_cast<int>(std::lround(kOutputDt / h));
  auto acc = [&](double x, double v) {
    return -2 * zeta0 * wn * v - c * std::abs(v) * v - wn * wn * x;
  };
  double x = x0, v = 0.0;
  std::vector<double> out;
  const int steps = static_cast<int>(duration / kOutputDt);
  for (int k = 0; k < steps; ++k) {
    out.push_back(x + offset);
    for (int s = 0; s < sub; ++s) {
      const double k1x = v, k1v = acc(x, v);
      const double k2x = v + 0.5 * h * k1v, k2v = acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
      const double k3x = v + 0.5 * h * k2v, k3v = acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
      const double k4x = v + h * k3v, k4v = acc(x + h * k3x, v + h * k3v);
      x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
      v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
  }
  return out;
}

}  // namespace

TEST(Decay, DefaultOptionsAreValid) {
  EXPECT_NO_THROW(ba::DecayOptions{}.validate());
  ba::DecayOptions o;
  o.min_peak_fraction = 1.5;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

TEST(Decay, LinearDampingIsExact) {
  // Peaks from a parabola through 3 samples of 400 per period: peak time error ~1e-4 s and
  // amplitude error ~1e-6 relative, so zeta to 1e-4 relative and the period to 1e-5.
  constexpr double kZetaTol = 1e-4, kPeriodTol = 1e-5;
  const double zeta = 0.05, period = 2.0;
  const auto x = oscillator(zeta, 0.0, period, 0.1, 40.0, 0.3);
  ba::DecayOptions o;
  o.equilibrium = 0.3;  // the record mean is biased by the decaying oscillation
  const auto r = ba::analyse_decay(x, kOutputDt, o);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_GT(r.half_cycles.size(), 20u);
  for (const auto& h : r.half_cycles) EXPECT_CLOSE(h.damping_ratio, zeta, kZetaTol, 0.0);
  EXPECT_CLOSE(r.zeta_intercept, zeta, kZetaTol, 0.0);
  EXPECT_NEAR(r.zeta_slope, 0.0, 1e-3);
  EXPECT_CLOSE(r.damped_period, period / std::sqrt(1 - zeta * zeta), kPeriodTol, 0.0);
  EXPECT_CLOSE(r.natural_period, period, kPeriodTol, 0.0);
  EXPECT_TRUE(r.half_cycles[0].from_positive_peak != r.half_cycles[1].from_positive_peak);
}

TEST(Decay, LinearPlusQuadraticDamping) {
  // zeta0 = 0.02 and c = 2 1/m from X = 0.1 m: zeta_eq = 0.02 + 0.85 X, from 0.105 at X = 0.1 m
  // down to 0.02. The equivalence is first order in the damping per cycle: the fit recovers
  // z1 = 4c / (3 pi) and z0 within 5 %, the natural period within 0.5 %.
  constexpr double kFitTol = 0.05, kPeriodTol = 5e-3;
  const double zeta0 = 0.02, c = 2.0, period = 2.0;
  const auto x = oscillator(zeta0, c, period, 0.1, 60.0);
  ba::DecayOptions o;
  o.equilibrium = 0.0;
  const auto r = ba::analyse_decay(x, kOutputDt, o);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_CLOSE(r.zeta_slope, 4 * c / (3 * pi), kFitTol, 0.0);
  EXPECT_CLOSE(r.zeta_intercept, zeta0, kFitTol, 0.0);
  EXPECT_CLOSE(r.natural_period, period, kPeriodTol, 0.0);
}

TEST(Decay, BandPassRemovesACoupledMode) {
  // A slow 0.05 Hz drift (another degree of freedom) on top of the decay: without the filter
  // the peaks are biased; the band-pass 0.2..1 Hz recovers zeta within 2 % (the filter's
  // edge effects at the record ends cost the first and last peaks a little).
  const double zeta = 0.04, period = 2.0;
  auto x = oscillator(zeta, 0.0, period, 0.1, 60.0);
  for (std::size_t j = 0; j < x.size(); ++j) x[j] += 0.03 * std::sin(2 * pi * 0.05 * j * kOutputDt);
  ba::DecayOptions o;
  o.band_low_hz = 0.2;
  o.band_high_hz = 1.0;
  o.band_transition_hz = 0.1;
  o.equilibrium = 0.0;
  o.skip_peaks = 1;
  const auto r = ba::analyse_decay(x, kOutputDt, o);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_CLOSE(r.mean_damping_ratio, zeta, 0.02, 0.0);
  EXPECT_CLOSE(r.natural_period, period, 1e-3, 0.0);
}

TEST(Decay, TooFewPeaksIsAResultNotACrash) {
  const std::vector<double> flat(100, 1.0);
  const auto r = ba::analyse_decay(flat, kOutputDt);
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.message.empty());
}
