#include "engine/analysis/decay.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include "engine/analysis/spectral.hpp"

namespace basintwin::analysis {

namespace {
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
}  // namespace

void DecayOptions::validate() const {
  if (std::isinf(equilibrium)) {
    throw std::invalid_argument("DecayOptions.equilibrium = " + num(equilibrium) +
                                "; must be finite (or NaN for the record's mean)");
  }
  const bool filter = band_low_hz != 0.0 || band_high_hz != 0.0;
  if (filter && !(band_low_hz >= 0.0 && band_high_hz > band_low_hz)) {
    throw std::invalid_argument("DecayOptions.band_low_hz = " + num(band_low_hz) +
                                ", band_high_hz = " + num(band_high_hz) +
                                "; need 0 <= band_low_hz < band_high_hz (both 0: no filter)");
  }
  if (!(band_transition_hz >= 0.0)) {
    throw std::invalid_argument("DecayOptions.band_transition_hz = " + num(band_transition_hz) +
                                "; must be >= 0");
  }
  if (!(min_peak_fraction > 0.0 && min_peak_fraction < 1.0)) {
    throw std::invalid_argument("DecayOptions.min_peak_fraction = " + num(min_peak_fraction) +
                                "; must be in (0, 1)");
  }
}

DecayResult analyse_decay(std::span<const double> x_in, double dt, const DecayOptions& options) {
  options.validate();
  if (!(dt > 0.0)) throw std::invalid_argument("analyse_decay: dt = " + num(dt) + "; must be > 0");
  for (std::size_t i = 0; i < x_in.size(); ++i) {
    if (std::isnan(x_in[i])) {
      throw std::invalid_argument("analyse_decay: sample " + std::to_string(i) + " is NaN");
    }
  }
  DecayResult res;
  std::vector<double> x(x_in.begin(), x_in.end());
  if (options.band_low_hz != 0.0 || options.band_high_hz != 0.0) {
    // Filter the even (mirror) extension [x, reversed x]: a decay record starts at the held
    // displacement and ends near equilibrium, and the jump of its periodic extension would
    // make the filter ring over the first cycles; the mirrored record has no jump.
    std::vector<double> mirrored(x);
    mirrored.insert(mirrored.end(), x.rbegin(), x.rend());
    const auto filtered = band_pass(mirrored, dt, options.band_low_hz, options.band_high_hz,
                                    options.band_transition_hz);
    std::copy(filtered.begin(), filtered.begin() + static_cast<std::ptrdiff_t>(x.size()),
              x.begin());
  }
  const std::size_t n = x.size();
  if (n < 5) {
    res.message = "record of " + std::to_string(n) + " samples is too short";
    return res;
  }
  double mean = options.equilibrium;
  if (std::isnan(mean)) {
    mean = 0.0;
    for (double v : x) mean += v;
    mean /= static_cast<double>(n);
  }
  res.equilibrium = mean;
  double largest = 0.0;
  for (auto& v : x) {
    v -= mean;
    largest = std::max(largest, std::abs(v));
  }
  const double band = options.min_peak_fraction * largest;

  // Half waves: runs between sign changes of x, with hysteresis +-band so that noise around
  // zero does not split a half wave. Each run's extreme is a peak.
  struct Run {
    std::size_t extreme;
  };
  std::vector<Run> runs;
  int sign = 0;
  std::size_t extreme = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int s = x[i] > band ? 1 : (x[i] < -band ? -1 : 0);
    if (s != 0 && s != sign) {
      if (sign != 0) runs.push_back({extreme});
      sign = s;
      extreme = i;
    } else if (s != 0 && std::abs(x[i]) > std::abs(x[extreme])) {
      extreme = i;
    }
  }
  if (sign != 0) runs.push_back({extreme});  // the last half wave, cut by the record end
  for (const auto& r : runs) {
    // An extreme on the first or last sample is where the record starts or stops, not a peak
    // (a decay released from rest at the first sample, or cut while still rising).
    const std::size_t i = r.extreme;
    if (i == 0 || i + 1 >= n) continue;
    // Parabola through the three samples around the extreme.
    const double y0 = x[i - 1], y1 = x[i], y2 = x[i + 1];
    const double denom = y0 - 2.0 * y1 + y2;
    double shift = 0.0, value = y1;
    if (denom != 0.0) {
      shift = 0.5 * (y0 - y2) / denom;
      value = y1 - 0.25 * (y0 - y2) * shift;
    }
    res.peaks.push_back({(static_cast<double>(i) + shift) * dt, value});
  }
  // The decay ends at the first missing half cycle (a gap of more than 1.5 times the median
  // spacing): later peaks are noise or drift that crossed the hysteresis band.
  if (res.peaks.size() >= 3) {
    std::vector<double> gaps;
    for (std::size_t k = 0; k + 1 < res.peaks.size(); ++k) {
      gaps.push_back(res.peaks[k + 1].time - res.peaks[k].time);
    }
    std::vector<double> sorted = gaps;
    std::nth_element(sorted.begin(),
                     sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    const double median = sorted[sorted.size() / 2];
    for (std::size_t k = 0; k < gaps.size(); ++k) {
      if (gaps[k] > 1.5 * median) {
        res.peaks.resize(k + 1);
        break;
      }
    }
  }
  if (options.skip_peaks > 0) {
    res.peaks.erase(res.peaks.begin(),
                    res.peaks.begin() + static_cast<std::ptrdiff_t>(
                                            std::min(options.skip_peaks, res.peaks.size())));
  }
  if (res.peaks.size() < 3) {
    res.message = "only " + std::to_string(res.peaks.size()) +
                  " peaks above min_peak_fraction of the largest; a decay needs at least 3";
    return res;
  }
  for (std::size_t k = 0; k + 1 < res.peaks.size(); ++k) {
    const double a = std::abs(res.peaks[k].value), b = std::abs(res.peaks[k + 1].value);
    const double delta = std::log(a / b);
    res.half_cycles.push_back(
        {0.5 * (a + b), delta / std::sqrt(std::numbers::pi * std::numbers::pi + delta * delta),
         res.peaks[k].time, res.peaks[k].value > 0.0});
  }
  // Least squares zeta = z0 + z1 * amplitude.
  const double m = static_cast<double>(res.half_cycles.size());
  double sa = 0.0, sz = 0.0;
  for (const auto& h : res.half_cycles) {
    sa += h.amplitude;
    sz += h.damping_ratio;
  }
  const double ma = sa / m, mz = sz / m;
  double saa = 0.0, saz = 0.0;
  for (const auto& h : res.half_cycles) {
    saa += (h.amplitude - ma) * (h.amplitude - ma);
    saz += (h.amplitude - ma) * (h.damping_ratio - mz);
  }
  res.zeta_slope = saa > 0.0 ? saz / saa : 0.0;
  res.zeta_intercept = mz - res.zeta_slope * ma;
  res.mean_damping_ratio = mz;
  res.damped_period = 2.0 * (res.peaks.back().time - res.peaks.front().time) /
                      static_cast<double>(res.peaks.size() - 1);
  res.natural_period = res.damped_period * std::sqrt(std::max(0.0, 1.0 - mz * mz));
  res.ok = true;
  return res;
}

}  // namespace basintwin::analysis
