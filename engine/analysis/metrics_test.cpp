// Summary metrics, free-packet arrival, steepness scaling and comparison of two series.
// Sources: constructed signals with known answers (a packet placed at a known time, a copy
// shifted by a known lag and scaled by a known factor, a cubic response whose spread across
// amplitudes follows analytically from its coefficients).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "engine/analysis/metrics.hpp"
#include "tests/testing/closeness.hpp"

namespace ba = basintwin::analysis;
using std::numbers::pi;

namespace {

std::vector<double> times(std::size_t n, double dt) {
  std::vector<double> t(n);
  for (std::size_t j = 0; j < n; ++j) t[j] = j * dt;
  return t;
}

double packet(double t, double t0, double width, double f) {
  return std::exp(-0.5 * (t - t0) * (t - t0) / (width * width)) * std::cos(2 * pi * f * (t - t0));
}

}  // namespace

TEST(Metrics, FindPeakSkipsNan) {
  const std::vector<double> x = {0.1, -0.7, std::nan(""), 0.5};
  const auto p = ba::find_peak(x, times(4, 0.5));
  EXPECT_TRUE(p.valid);
  EXPECT_EQ(p.peak, 0.7);
  EXPECT_EQ(p.value, -0.7);
  EXPECT_EQ(p.time, 0.5);
  EXPECT_EQ(p.nan_count, 1u);
  const std::vector<double> all_nan = {std::nan(""), std::nan("")};
  EXPECT_FALSE(ba::find_peak(all_nan, times(2, 0.5)).valid);
}

TEST(Metrics, FreeSuperharmonicPacketArrival) {
  // Group at 30 s (envelope width 2 s, 0.5 Hz); bound superharmonic 0.1 env^2 at 1 Hz with the
  // group; a free 1 Hz packet of 0.03 at 35 s (width 2 s). The bound envelope's slope at 35 s,
  // -0.1 * 2.5 * exp(-6.25) = -4.8e-4 per s, over the free hump's curvature 0.03 / 4 per s^2,
  // pulls the maximum 0.064 s earlier (first order). Tolerance 0.02 s on that estimate covers
  // the second-order terms and the 0.005 s sampling.
  constexpr double kExpectedArrival = 35.0 - 0.064, kArrivalTol = 0.02;
  const double dt = 0.005;
  const std::size_t n = 12000;
  const auto t = times(n, dt);
  std::vector<double> odd(n), bound(n), with_free(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double e = std::exp(-0.5 * (t[j] - 30) * (t[j] - 30) / 4.0);
    odd[j] = e * std::cos(2 * pi * 0.5 * (t[j] - 30));
    bound[j] = 0.1 * e * e * std::cos(2 * pi * 1.0 * (t[j] - 30));
    with_free[j] = bound[j] + 0.03 * packet(t[j], 35.0, 2.0, 1.0);
  }
  const auto f = ba::free_superharmonic_packet(odd, with_free, t);
  ASSERT_TRUE(f.found);
  EXPECT_NEAR(f.arrival_time, kExpectedArrival, kArrivalTol);
  EXPECT_NEAR(f.envelope_peak, 0.03, 0.002);
  EXPECT_NEAR(f.group_time, 30.0, 0.01);
  EXPECT_GT(f.search_from, 30.0);
  EXPECT_FALSE(ba::free_superharmonic_packet(odd, bound, t).found);  // bound only: no packet
  // A linear record (a first-order paddle signal) has an even part at round-off level only:
  // that is no packet, however its noise is shaped.
  std::vector<double> noise(n);
  for (std::size_t j = 0; j < n; ++j) noise[j] = 1e-16 * packet(t[j], 40.0, 2.0, 1.0);
  EXPECT_FALSE(ba::free_superharmonic_packet(odd, noise, t).found);
}

TEST(Metrics, SteepnessScaling) {
  // Runs at A = 0.5, 1, 1.5 of odd = A l + beta A^3 l^3, even = A^2 q. Scaled: odd/A =
  // l + beta A^2 l^3, so the spread is |beta| std(A^2) rms(l^3) / rms(mean curve); even/A^2 = q
  // collapses exactly.
  const std::size_t n = 4000;
  const double dt = 0.01, beta = 0.2;
  const auto t = times(n, dt);
  std::vector<double> l(n), q(n);
  for (std::size_t j = 0; j < n; ++j) {
    l[j] = packet(t[j], 20, 3, 0.5);
    q[j] = 0.3 * packet(t[j], 20, 2, 1.0);
  }
  const std::vector<double> amplitudes = {0.5, 1.0, 1.5};
  std::vector<std::vector<double>> odd, even;
  for (double a : amplitudes) {
    std::vector<double> o(n), e(n);
    for (std::size_t j = 0; j < n; ++j) {
      o[j] = a * l[j] + beta * a * a * a * l[j] * l[j] * l[j];
      e[j] = a * a * q[j];
    }
    odd.push_back(o);
    even.push_back(e);
  }
  std::vector<ba::ScalingRun> runs;
  for (std::size_t k = 0; k < 3; ++k) runs.push_back({amplitudes[k], odd[k], even[k]});
  const auto s = ba::steepness_scaling(runs);
  double mean_a2 = 0.0, var_a2 = 0.0;
  for (double a : amplitudes) mean_a2 += a * a / 3.0;
  for (double a : amplitudes) var_a2 += (a * a - mean_a2) * (a * a - mean_a2) / 3.0;
  double rms_l3 = 0.0, rms_mean = 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    const double l3 = l[j] * l[j] * l[j];
    rms_l3 += l3 * l3 / n;
    const double m = l[j] + beta * mean_a2 * l3;
    rms_mean += m * m / n;
  }
  const double expected = beta * std::sqrt(var_a2) * std::sqrt(rms_l3) / std::sqrt(rms_mean);
  EXPECT_CLOSE(s.odd_collapse, expected, 1e-10, 0.0);
  EXPECT_LT(s.even_collapse, 1e-14);
  ASSERT_EQ(s.even_peak_scaled.size(), 3u);
  EXPECT_CLOSE(s.even_peak_scaled[2], s.even_peak_scaled[0], 1e-14, 0.0);
  EXPECT_GT(s.odd_peak_scaled[2], s.odd_peak_scaled[0]);  // beta > 0 stiffens the peak
  const std::vector<ba::ScalingRun> one = {runs[0]};
  EXPECT_THROW(ba::steepness_scaling(one), std::invalid_argument);
}

TEST(Metrics, CompareShiftedScaledCopy) {
  // sim(t) = 1.1 ref(t - 0.3 s): the lag is 60 samples, recovered to the sample; the peak
  // ratio is 1.1 because the packet is whole in both records.
  const double dt = 0.005;
  const std::size_t n = 8000;
  const auto t = times(n, dt);
  std::vector<double> ref(n), sim(n);
  for (std::size_t j = 0; j < n; ++j) {
    ref[j] = packet(t[j], 20.0, 2.0, 0.5);
    sim[j] = 1.1 * packet(t[j], 20.3, 2.0, 0.5);
  }
  const auto c = ba::compare_series(sim, ref, dt);
  EXPECT_NEAR(c.lag_s, 0.3, dt / 10);
  EXPECT_CLOSE(c.peak_ratio, 1.1, 1e-3, 0.0);
  EXPECT_GT(c.correlation_at_lag, 0.99999);
  EXPECT_LT(c.correlation, c.correlation_at_lag);
  const auto same = ba::compare_series(ref, ref, dt);
  EXPECT_EQ(same.nrmse, 0.0);
  EXPECT_CLOSE(same.correlation, 1.0, 1e-14, 0.0);
  // Exactly 0, not the FFT's round-off (the parabola through three equal-but-for-round-off
  // correlation values once gave 3.9e-15 s for two identical stored runs).
  EXPECT_EQ(same.lag_s, 0.0);
  // Early simulation: negative lag.
  const auto early = ba::compare_series(ref, sim, dt);
  EXPECT_NEAR(early.lag_s, -0.3, dt / 10);
  const std::vector<double> zero(n, 0.0);
  EXPECT_THROW(ba::compare_series(ref, zero, dt), std::invalid_argument);
}

TEST(Metrics, SummaryMeasuresMeanCarryingPartsFromTheStaticLevel) {
  // A line tension: pretension T0 = 66.7 N, a linear response 8 N cos(omega t) under the group
  // and a slow drift of 2 N. Crest and trough share T0 and the drift (even), the linear part
  // flips (odd). The even part's peak "about 0" would be T0 + 2 = 68.7 N, 8.6 times the odd
  // peak; about the static level (the record's quiet start) it is the 2 N drift, 0.25 of it.
  constexpr double kT0 = 66.7, kLinear = 8.0, kDrift = 2.0;
  const double dt = 0.01;
  const std::size_t n = 6000;
  const auto t = times(n, dt);
  basintwin::io::TimeSeriesTable crest, trough;
  crest.time = trough.time = t;
  crest.channels = trough.channels = {"tension.ML1"};
  crest.columns.assign(1, std::vector<double>(n));
  trough.columns.assign(1, std::vector<double>(n));
  for (std::size_t j = 0; j < n; ++j) {
    const double e = std::exp(-0.5 * (t[j] - 30) * (t[j] - 30) / 9.0);
    const double linear = kLinear * e * std::cos(2 * pi * 0.5 * (t[j] - 30));
    const double drift = kDrift * std::exp(-0.5 * (t[j] - 31) * (t[j] - 31) / 36.0);
    crest.columns[0][j] = kT0 + drift + linear;
    trough.columns[0][j] = kT0 + drift - linear;
  }
  ba::DecomposeOptions options;
  options.split.cutoff_hz = 0.25;
  const auto d = ba::decompose_pair({"crest", &crest}, {"trough", &trough}, options);
  const auto s = ba::summarize(d).front();
  // The drift's tail at t <= 2 s is exp(-0.5 * 29^2 / 36) = 9e-6 of it.
  EXPECT_NEAR(s.baseline, kT0, 1e-4);
  EXPECT_EQ(s.parts[1].part, "even");
  EXPECT_NEAR(s.parts[1].peak.peak, kDrift, 1e-3);
  EXPECT_NEAR(s.parts[1].peak.reference, kT0, 1e-4);
  EXPECT_NEAR(s.parts[1].peak.value, kT0 + kDrift, 1e-3);  // the signed sample, not shifted
  EXPECT_NEAR(s.parts[1].peak.ratio_to_odd, kDrift / kLinear, 1e-3);
  EXPECT_NEAR(s.parts[0].peak.peak, kLinear, 1e-9);  // odd is zero-mean: measured from 0
  EXPECT_EQ(s.parts[0].peak.reference, 0.0);
  // Without a baseline window the old definition (from 0) comes back.
  ba::SummaryOptions from_zero;
  from_zero.baseline_window_s = 0.0;
  EXPECT_NEAR(ba::summarize(d, from_zero).front().parts[1].peak.peak, kT0 + kDrift, 1e-3);
  from_zero.baseline_window_s = -1.0;
  EXPECT_THROW(ba::summarize(d, from_zero), std::invalid_argument);
  // A window longer than any record is the whole record's first tenth, however many steps it
  // spans (1e302 of them here: more than a size_t holds; decompose_fuzz found the conversion).
  ba::SummaryOptions huge;
  huge.baseline_window_s = 1e300;
  ba::SummaryOptions whole;
  whole.baseline_window_s = static_cast<double>(n) * dt;
  EXPECT_EQ(ba::summarize(d, huge).front().baseline, ba::summarize(d, whole).front().baseline);
}

TEST(Metrics, RoundOffChannelsAreNegligibleWithinTheirUnit) {
  // A unidirectional case: surge responds (0.08 m odd, 0.03 m even), sway is round-off
  // (1e-15 m, as the engine gives it for waves along +x), roll round-off beside pitch; a
  // channel with no known unit ("probe") is compared with nothing but itself; heave here is
  // purely even (a set-down), so its odd part is round-off and its ratios mean nothing, but
  // the channel does. Threshold: SummaryOptions::negligible_fraction = 1e-9.
  const double dt = 0.01;
  const std::size_t n = 6000;
  const auto t = times(n, dt);
  const std::vector<std::string> names{"surge", "sway", "heave", "roll", "pitch", "probe"};
  // {odd amplitude, even amplitude} per channel.
  const std::vector<std::pair<double, double>> amplitude{
      {0.08, 0.03}, {1e-15, 2e-15}, {1e-18, 0.01}, {4e-14, 1.6e-13}, {1.9, 0.9}, {1e-12, 0.0}};
  basintwin::io::TimeSeriesTable crest, trough;
  crest.time = trough.time = t;
  crest.channels = trough.channels = names;
  crest.columns.assign(names.size(), std::vector<double>(n));
  trough.columns.assign(names.size(), std::vector<double>(n));
  for (std::size_t c = 0; c < names.size(); ++c) {
    for (std::size_t j = 0; j < n; ++j) {
      const double e = std::exp(-0.5 * (t[j] - 30) * (t[j] - 30) / 9.0);
      const double linear = amplitude[c].first * e * std::cos(2 * pi * 0.5 * (t[j] - 30));
      const double even = amplitude[c].second * e * e;
      crest.columns[c][j] = even + linear;
      trough.columns[c][j] = even - linear;
    }
  }
  ba::DecomposeOptions options;
  options.split.cutoff_hz = 0.5;
  const auto d = ba::decompose_pair({"crest", &crest}, {"trough", &trough}, options);
  const auto summary = ba::summarize(d);
  ASSERT_EQ(summary.size(), names.size());
  const auto& surge = summary[0];
  EXPECT_FALSE(surge.negligible);
  EXPECT_NEAR(surge.parts[1].peak.ratio_to_odd, 0.03 / 0.08, 1e-3);
  EXPECT_TRUE(surge.free_packet.group_time > 0.0);  // searched
  for (const std::size_t c : {1u, 3u}) {            // sway beside surge, roll beside pitch
    const auto& s = summary[c];
    EXPECT_TRUE(s.negligible) << s.channel;
    EXPECT_FALSE(s.free_packet.found) << s.channel;
    EXPECT_EQ(s.free_packet.group_time, 0.0) << s.channel << ": no packet searched";
    for (const auto& p : s.parts) EXPECT_TRUE(std::isnan(p.peak.ratio_to_odd)) << s.channel;
    EXPECT_GT(s.parts[0].peak.peak, 0.0) << s.channel << ": the peaks themselves are kept";
  }
  const auto& heave = summary[2];
  EXPECT_FALSE(heave.negligible);
  EXPECT_NEAR(heave.parts[1].peak.peak, 0.01, 1e-6);
  for (const auto& p : heave.parts) EXPECT_TRUE(std::isnan(p.peak.ratio_to_odd)) << p.part;
  EXPECT_FALSE(summary[4].negligible);  // pitch
  const auto& probe = summary[5];       // unknown unit: its own scale
  EXPECT_FALSE(probe.negligible);
  EXPECT_NEAR(probe.parts[0].peak.ratio_to_odd, 1.0, 1e-12);
  // Threshold 0 keeps every non-zero channel; outside [0, 1) is refused.
  ba::SummaryOptions keep_all;
  keep_all.negligible_fraction = 0.0;
  EXPECT_FALSE(ba::summarize(d, keep_all)[1].negligible);
  keep_all.negligible_fraction = 1.0;
  EXPECT_THROW(ba::summarize(d, keep_all), std::invalid_argument);
}
