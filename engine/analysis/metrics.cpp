#include "engine/analysis/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <stdexcept>
#include <string_view>

#include "engine/analysis/fft_detail.hpp"
#include "engine/analysis/spectral.hpp"
#include "engine/io/channels.hpp"

namespace basintwin::analysis {

namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

double rms(std::span<const double> x) {
  double s = 0.0;
  for (double v : x) s += v * v;
  return x.empty() ? 0.0 : std::sqrt(s / static_cast<double>(x.size()));
}

void require_no_nan(std::span<const double> x, const std::string& what) {
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isnan(x[i])) {
      throw std::invalid_argument(what + ": sample " + std::to_string(i) + " is NaN");
    }
  }
}

// Pearson correlation of a[i] and b[i] over i in [0, n).
double pearson(const double* a, const double* b, std::size_t n) {
  if (n < 2) return 0.0;
  double ma = 0.0, mb = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= static_cast<double>(n);
  mb /= static_cast<double>(n);
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return saa > 0.0 && sbb > 0.0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

}  // namespace

PartPeak find_peak(std::span<const double> x, std::span<const double> time, double reference) {
  if (x.size() != time.size()) {
    throw std::invalid_argument("find_peak: " + std::to_string(x.size()) + " samples but " +
                                std::to_string(time.size()) + " times");
  }
  PartPeak p;
  p.reference = reference;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isnan(x[i])) {
      ++p.nan_count;
      continue;
    }
    if (!p.valid || std::abs(x[i] - reference) > p.peak) {
      p.valid = true;
      p.peak = std::abs(x[i] - reference);
      p.value = x[i];
      p.time = time[i];
      p.index = i;
    }
  }
  return p;
}

void FreePacketOptions::validate() const {
  if (!(group_end_fraction > 0.0 && group_end_fraction < 1.0)) {
    throw std::invalid_argument("FreePacketOptions.group_end_fraction = " +
                                num(group_end_fraction) + "; must be in (0, 1)");
  }
  if (!(min_relative_height >= 0.0 && min_relative_height < 1.0)) {
    throw std::invalid_argument("FreePacketOptions.min_relative_height = " +
                                num(min_relative_height) + "; must be in [0, 1)");
  }
  if (!(min_relative_to_odd >= 0.0 && min_relative_to_odd < 1.0)) {
    throw std::invalid_argument("FreePacketOptions.min_relative_to_odd = " +
                                num(min_relative_to_odd) + "; must be in [0, 1)");
  }
}

FreePacket free_superharmonic_packet(std::span<const double> odd,
                                     std::span<const double> even_super,
                                     std::span<const double> time,
                                     const FreePacketOptions& options) {
  options.validate();
  if (odd.size() != even_super.size() || odd.size() != time.size()) {
    throw std::invalid_argument(
        "free_superharmonic_packet: odd, even_super and time differ in length");
  }
  require_no_nan(odd, "free_superharmonic_packet (odd)");
  require_no_nan(even_super, "free_superharmonic_packet (even_super)");
  FreePacket f;
  const std::size_t n = odd.size();
  if (n < 3) return f;
  thread_local std::vector<double> env_odd, env_super;  // reused across channels and calls
  env_odd.resize(n);
  env_super.resize(n);
  detail::envelope_into(odd, env_odd);
  detail::envelope_into(even_super, env_super);
  const std::size_t group =
      static_cast<std::size_t>(std::max_element(env_odd.begin(), env_odd.end()) - env_odd.begin());
  f.group_time = time[group];
  std::size_t start = group;
  while (start < n && env_odd[start] >= options.group_end_fraction * env_odd[group]) ++start;
  if (start >= n - 1) return f;
  f.search_from = time[start];
  const double floor =
      std::max(options.min_relative_height * *std::max_element(env_super.begin(), env_super.end()),
               options.min_relative_to_odd * env_odd[group]);
  for (std::size_t i = std::max<std::size_t>(start, 1); i + 1 < n; ++i) {
    if (env_super[i] > floor && env_super[i] >= env_super[i - 1] &&
        env_super[i] > env_super[i + 1] && (!f.found || env_super[i] > f.envelope_peak)) {
      f.found = true;
      f.envelope_peak = env_super[i];
      f.arrival_time = time[i];
    }
  }
  return f;
}

void SummaryOptions::validate() const {
  free_packet.validate();
  if (!(baseline_window_s >= 0.0) || !std::isfinite(baseline_window_s)) {
    throw std::invalid_argument("SummaryOptions.baseline_window_s = " + num(baseline_window_s) +
                                "; must be finite and >= 0");
  }
  if (!(negligible_fraction >= 0.0 && negligible_fraction < 1.0)) {
    throw std::invalid_argument("SummaryOptions.negligible_fraction = " + num(negligible_fraction) +
                                "; must be in [0, 1)");
  }
}

namespace {

// Median of the finite samples of the first `window` seconds of x (at most a tenth of it).
double baseline_of(const std::vector<double>& x, double dt, double window) {
  if (window <= 0.0 || x.empty() || !(dt > 0.0)) return 0.0;
  // window / dt is compared as a double first: a long window over a tiny step (1e300 samples)
  // does not fit a size_t, and converting it would be undefined (found by decompose_fuzz).
  const double window_samples = window / dt;
  const std::size_t by_window = window_samples >= static_cast<double>(x.size())
                                    ? x.size()
                                    : static_cast<std::size_t>(window_samples) + 1;
  const auto n = std::min<std::size_t>(x.size() / 10 + 1, by_window);
  std::vector<double> head;
  head.reserve(n);
  for (std::size_t i = 0; i < n && i < x.size(); ++i) {
    if (std::isfinite(x[i])) head.push_back(x[i]);
  }
  if (head.empty()) return 0.0;
  const auto mid = head.begin() + static_cast<std::ptrdiff_t>(head.size() / 2);
  std::nth_element(head.begin(), mid, head.end());
  return *mid;
}

double largest_part_peak(const ChannelSummary& s) {
  double largest = 0.0;
  for (const auto& p : s.parts) {
    if (p.peak.valid) largest = std::max(largest, p.peak.peak);
  }
  return largest;
}

}  // namespace

std::vector<bool> negligible_channels(std::span<const std::string> names,
                                      std::span<const double> peaks, double fraction) {
  if (names.size() != peaks.size()) {
    throw std::invalid_argument("negligible_channels: " + std::to_string(names.size()) +
                                " names but " + std::to_string(peaks.size()) + " peaks");
  }
  std::map<std::string, double, std::less<>> largest_of_unit;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string_view unit = io::channel_unit(names[i]);
    if (unit.empty()) continue;
    auto [it, inserted] = largest_of_unit.try_emplace(std::string(unit), 0.0);
    it->second = std::max(it->second, peaks[i]);
  }
  std::vector<bool> negligible(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto unit = largest_of_unit.find(io::channel_unit(names[i]));
    const double scale = unit == largest_of_unit.end() ? peaks[i] : unit->second;
    negligible[i] = !(peaks[i] > 0.0 && peaks[i] > fraction * scale);
  }
  return negligible;
}

namespace {

// Flags the round-off channels (ChannelSummary::negligible) by comparing each channel with
// the largest of its unit, and sets every part's ratio to the odd peak.
void mark_negligible(std::vector<ChannelSummary>& summaries, double fraction) {
  std::vector<std::string> names;
  std::vector<double> peaks;
  for (const auto& s : summaries) {
    names.push_back(s.channel);
    peaks.push_back(largest_part_peak(s));
  }
  const std::vector<bool> negligible = negligible_channels(names, peaks, fraction);
  for (std::size_t i = 0; i < summaries.size(); ++i) {
    auto& s = summaries[i];
    const double largest = peaks[i];
    s.negligible = negligible[i];
    const double odd_peak = s.parts[0].peak.peak;
    const bool odd_meaningful =
        s.parts[0].peak.valid && odd_peak > 0.0 && odd_peak > fraction * largest;
    for (auto& p : s.parts) {
      p.peak.ratio_to_odd = !s.negligible && odd_meaningful
                                ? p.peak.peak / odd_peak
                                : std::numeric_limits<double>::quiet_NaN();
    }
  }
}

}  // namespace

std::vector<ChannelSummary> summarize(const Decomposition& d, const FreePacketOptions& options) {
  SummaryOptions summary_options;
  summary_options.free_packet = options;
  return summarize(d, summary_options);
}

std::vector<ChannelSummary> summarize(const Decomposition& d, const SummaryOptions& options) {
  options.validate();
  std::vector<ChannelSummary> out;
  for (const auto& c : d.channels) {
    ChannelSummary s;
    s.channel = c.channel;
    s.complete = c.complete;
    s.message = c.message;
    const std::vector<double>& mean_carrier = d.four_phase && c.even.empty() ? c.h0 : c.even;
    s.baseline = baseline_of(mean_carrier, d.dt, options.baseline_window_s);
    // Parts that carry the record's mean are measured from the baseline.
    struct Part {
      const char* name;
      const std::vector<double>* values;
      bool carries_mean;
    };
    std::vector<Part> parts = {{"odd", &c.odd, false},
                               {"even", &c.even, true},
                               {"even_sub", &c.even_sub, true},
                               {"even_super", &c.even_super, false}};
    if (d.four_phase) {
      parts.insert(
          parts.end(),
          {{"h0", &c.h0, true}, {"h1", &c.h1, false}, {"h2", &c.h2, false}, {"h3", &c.h3, false}});
    }
    for (const auto& part : parts) {
      s.parts.push_back(
          {part.name, find_peak(*part.values, d.time, part.carries_mean ? s.baseline : 0.0)});
    }
    out.push_back(std::move(s));
  }
  mark_negligible(out, options.negligible_fraction);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto& c = d.channels[i];
    if (c.complete && !out[i].negligible) {
      out[i].free_packet =
          free_superharmonic_packet(c.odd, c.even_super, d.time, options.free_packet);
    }
  }
  return out;
}

ScalingResult steepness_scaling(std::span<const ScalingRun> runs) {
  if (runs.size() < 2) {
    throw std::invalid_argument("steepness_scaling: " + std::to_string(runs.size()) +
                                " runs; a series needs at least 2");
  }
  const std::size_t n = runs[0].odd.size();
  for (std::size_t j = 0; j < runs.size(); ++j) {
    const auto& r = runs[j];
    if (!(r.focus_amplitude > 0.0)) {
      throw std::invalid_argument("steepness_scaling: run " + std::to_string(j) +
                                  " focus_amplitude = " + num(r.focus_amplitude) + "; must be > 0");
    }
    if (r.odd.size() != n || r.even.size() != n) {
      throw std::invalid_argument("steepness_scaling: run " + std::to_string(j) +
                                  " has parts of a different length than run 0 (" +
                                  std::to_string(n) + " samples)");
    }
    require_no_nan(r.odd, "steepness_scaling: run " + std::to_string(j) + " odd");
    require_no_nan(r.even, "steepness_scaling: run " + std::to_string(j) + " even");
  }
  ScalingResult out;
  out.odd_mean_scaled.assign(n, 0.0);
  out.even_mean_scaled.assign(n, 0.0);
  const double inv_runs = 1.0 / static_cast<double>(runs.size());
  for (const auto& r : runs) {
    const double a = r.focus_amplitude;
    double po = 0.0, pe = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      out.odd_mean_scaled[i] += inv_runs * r.odd[i] / a;
      out.even_mean_scaled[i] += inv_runs * r.even[i] / (a * a);
      po = std::max(po, std::abs(r.odd[i]));
      pe = std::max(pe, std::abs(r.even[i]));
    }
    out.odd_peak_scaled.push_back(po / a);
    out.even_peak_scaled.push_back(pe / (a * a));
  }
  double so = 0.0, se = 0.0;
  for (const auto& r : runs) {
    const double a = r.focus_amplitude;
    for (std::size_t i = 0; i < n; ++i) {
      const double dodd = r.odd[i] / a - out.odd_mean_scaled[i];
      const double deven = r.even[i] / (a * a) - out.even_mean_scaled[i];
      so += dodd * dodd;
      se += deven * deven;
    }
  }
  const double count = static_cast<double>(n * runs.size());
  const double ro = rms(out.odd_mean_scaled), re = rms(out.even_mean_scaled);
  out.odd_collapse = ro > 0.0 ? std::sqrt(so / count) / ro : 0.0;
  out.even_collapse = re > 0.0 ? std::sqrt(se / count) / re : 0.0;
  return out;
}

void ComparisonOptions::validate() const {
  if (!(max_lag_s >= 0.0) || !std::isfinite(max_lag_s)) {
    throw std::invalid_argument("ComparisonOptions.max_lag_s = " + num(max_lag_s) +
                                "; must be >= 0 (0: a quarter of the record)");
  }
}

Comparison compare_series(std::span<const double> sim, std::span<const double> ref, double dt,
                          const ComparisonOptions& options) {
  options.validate();
  if (sim.size() != ref.size()) {
    throw std::invalid_argument("compare_series: simulated has " + std::to_string(sim.size()) +
                                " samples, reference " + std::to_string(ref.size()));
  }
  if (!(dt > 0.0)) throw std::invalid_argument("compare_series: dt = " + num(dt) + "; must be > 0");
  require_no_nan(sim, "compare_series (simulated)");
  require_no_nan(ref, "compare_series (reference)");
  const std::size_t n = sim.size();
  const double ref_rms = rms(ref);
  if (n < 2 || !(ref_rms > 0.0)) {
    throw std::invalid_argument("compare_series: the reference has zero RMS (or < 2 samples)");
  }
  Comparison c;
  double se = 0.0, ps = 0.0, pr = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    se += (sim[i] - ref[i]) * (sim[i] - ref[i]);
    ps = std::max(ps, std::abs(sim[i]));
    pr = std::max(pr, std::abs(ref[i]));
  }
  c.nrmse = std::sqrt(se / static_cast<double>(n)) / ref_rms;
  c.correlation = pearson(sim.data(), ref.data(), n);
  c.peak_ratio = ps / pr;

  // Cross-correlation c[k] = sum_j s[j + k] r[j] by FFT with zero padding (no wrap-around).
  const std::size_t max_lag = std::min<std::size_t>(
      n - 2, options.max_lag_s > 0.0 ? static_cast<std::size_t>(options.max_lag_s / dt) : n / 4);
  std::size_t m = 2 * n;
  while (!is_fast_fft_length(m) || m % 2 != 0) ++m;
  std::vector<double> s(m, 0.0), r(m, 0.0);
  double ms = 0.0, mr = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    ms += sim[i];
    mr += ref[i];
  }
  ms /= static_cast<double>(n);
  mr /= static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) {
    s[i] = sim[i] - ms;
    r[i] = ref[i] - mr;
  }
  auto& fft = detail::thread_fft();
  std::vector<std::complex<double>> fs, fr;
  fft.forward(s, fs);
  fft.forward(r, fr);
  for (std::size_t k = 0; k < fs.size(); ++k) fs[k] *= std::conj(fr[k]);
  std::vector<double> cc(m);
  fft.inverse(fs, cc);
  auto at = [&](long k) {
    return cc[static_cast<std::size_t>(k >= 0 ? k : static_cast<long>(m) + k)];
  };
  long best = 0;
  const long lim = static_cast<long>(max_lag);
  for (long k = -lim; k <= lim; ++k) {
    if (at(k) > at(best)) best = k;
  }
  double refined = static_cast<double>(best);
  if (best > -lim && best < lim) {
    const double y0 = at(best - 1), y1 = at(best), y2 = at(best + 1);
    const double denom = y0 - 2.0 * y1 + y2;
    if (denom < 0.0) refined += 0.5 * (y0 - y2) / denom;
  }
  // Identical (or integer-shifted) records have y0 = y2 up to the FFT's round-off, and the
  // parabola's vertex then moves by ~1e-13 of a sample: that is not a lag. Offsets below
  // kLagResolution of a sample are dropped, so a run compared with itself reports lag 0.
  constexpr double kLagResolution = 1e-6;
  if (std::abs(refined - static_cast<double>(best)) < kLagResolution) {
    refined = static_cast<double>(best);
  }
  c.lag_s = refined * dt;
  const std::size_t shift = static_cast<std::size_t>(std::abs(best));
  c.correlation_at_lag = best >= 0 ? pearson(sim.data() + shift, ref.data(), n - shift)
                                   : pearson(sim.data(), ref.data() + shift, n - shift);
  return c;
}

}  // namespace basintwin::analysis
