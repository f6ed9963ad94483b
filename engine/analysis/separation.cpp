#include "engine/analysis/separation.hpp"

#include "engine/analysis/fft_detail.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace basintwin::analysis {

namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

void require_same_length(std::size_t a, std::size_t b, const char* what) {
  if (a != b) {
    throw std::invalid_argument(std::string(what) + ": records of different lengths (" +
                                std::to_string(a) + " and " + std::to_string(b) + " samples)");
  }
}

void require_split_input(std::span<const double> even, double dt, SplitFilter filter) {
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("split_even: dt = " + num(dt) +
                                " s; the sampling interval must be a positive finite number");
  }
  if (!(filter.cutoff_hz >= 0.0) || !std::isfinite(filter.cutoff_hz) ||
      !(filter.transition_width_hz >= 0.0) || !std::isfinite(filter.transition_width_hz)) {
    throw std::invalid_argument("split_even: cutoff_hz = " + num(filter.cutoff_hz) +
                                ", transition_width_hz = " + num(filter.transition_width_hz) +
                                "; both must be finite numbers >= 0");
  }
  for (std::size_t i = 0; i < even.size(); ++i) {
    if (std::isnan(even[i])) {
      throw std::invalid_argument("split_even: sample " + std::to_string(i) +
                                  " is NaN; remove or fill gaps before spectral analysis");
    }
  }
}

}  // namespace

void SplitOptions::validate() const {
  if (!(cutoff_hz >= 0.0) || !std::isfinite(cutoff_hz)) {
    throw std::invalid_argument(
        "SplitOptions.cutoff_hz = " + num(cutoff_hz) +
        "; must be 0 (default: cutoff_factor * fp) or a positive frequency [Hz]");
  }
  if (!(cutoff_factor > 0.0 && cutoff_factor < 2.0)) {
    throw std::invalid_argument("SplitOptions.cutoff_factor = " + num(cutoff_factor) +
                                "; must be in (0, 2) (the sum band is centred on 2 fp)");
  }
  if (!(transition_fraction >= 0.0 && transition_fraction < 2.0)) {
    throw std::invalid_argument("SplitOptions.transition_fraction = " + num(transition_fraction) +
                                "; must be in [0, 2) (0: sharp cut)");
  }
  if (!(peak_frequency_hz >= 0.0) || !std::isfinite(peak_frequency_hz)) {
    throw std::invalid_argument(
        "SplitOptions.peak_frequency_hz = " + num(peak_frequency_hz) +
        "; must be 0 (estimate from the odd part) or a positive frequency [Hz]");
  }
}

SplitFilter resolve_split_filter(const SplitOptions& options, double fp_hz) {
  options.validate();
  double cutoff = options.cutoff_hz;
  if (cutoff == 0.0) {
    const double fp = options.peak_frequency_hz > 0.0 ? options.peak_frequency_hz : fp_hz;
    if (!(fp > 0.0) || !std::isfinite(fp)) {
      throw std::invalid_argument(
          "SplitOptions: no cut-off: cutoff_hz and peak_frequency_hz are 0 and the estimated peak "
          "frequency is " +
          num(fp) + " Hz (a record without a primary peak); give cutoff_hz");
    }
    cutoff = options.cutoff_factor * fp;
  }
  return {cutoff, options.transition_fraction * cutoff};
}

EvenSplit split_even(std::span<const double> even, double dt, SplitFilter filter) {
  require_split_input(even, dt, filter);
  EvenSplit out;
  out.sub.resize(even.size());
  out.super.resize(even.size());
  const LowPassGain gain = filter.gain();
  detail::RealGainFilter(even.size(), dt, gain, gain.support_hz())
      .apply(even, out.sub, out.super.data());
  return out;
}

TwoPhaseParts separate_odd_even(std::span<const double> crest, std::span<const double> trough) {
  require_same_length(crest.size(), trough.size(), "separate_odd_even");
  TwoPhaseParts p;
  const std::size_t n = crest.size();
  p.odd.resize(n);
  p.even.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.odd[i] = 0.5 * (crest[i] - trough[i]);
    p.even[i] = 0.5 * (crest[i] + trough[i]);
  }
  return p;
}

TwoPhaseParts separate_two_phase(std::span<const double> crest, std::span<const double> trough,
                                 double dt, SplitFilter filter) {
  auto p = separate_odd_even(crest, trough);
  auto split = split_even(p.even, dt, filter);
  p.even_sub = std::move(split.sub);
  p.even_super = std::move(split.super);
  return p;
}

FourPhaseParts separate_four_phase(std::span<const double> x0, std::span<const double> x90,
                                   std::span<const double> x180, std::span<const double> x270) {
  FourPhaseParts p;
  detail::separate_four_phase_into(x0, x90, x180, x270, p.h0, p.h1, p.h2, p.h3);
  return p;
}

void detail::separate_four_phase_into(std::span<const double> x0, std::span<const double> x90,
                                      std::span<const double> x180, std::span<const double> x270,
                                      std::vector<double>& h0, std::vector<double>& h1,
                                      std::vector<double>& h2, std::vector<double>& h3) {
  require_same_length(x0.size(), x90.size(), "separate_four_phase (phase 0 and 90)");
  require_same_length(x0.size(), x180.size(), "separate_four_phase (phase 0 and 180)");
  require_same_length(x0.size(), x270.size(), "separate_four_phase (phase 0 and 270)");
  for (auto [x, name] : {std::pair{x0, "0"}, {x90, "90"}, {x180, "180"}, {x270, "270"}}) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (std::isnan(x[i])) {
        throw std::invalid_argument(std::string("separate_four_phase: phase ") + name +
                                    " record has NaN at sample " + std::to_string(i));
      }
    }
  }
  // H X_90 - H X_270 = H (X_90 - X_270): one Hilbert transform instead of two.
  const std::size_t n = x0.size();
  thread_local std::vector<double> d, hd;  // reused: a set transforms one length many times
  d.resize(n);
  hd.resize(n);
  for (std::size_t i = 0; i < n; ++i) d[i] = x90[i] - x270[i];
  detail::hilbert_into(d, hd);
  for (auto* h : {&h0, &h1, &h2, &h3}) h->resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double a = x0[i] - x180[i];
    h0[i] = 0.25 * (x0[i] + x90[i] + x180[i] + x270[i]);
    h1[i] = 0.25 * (a - hd[i]);
    h2[i] = 0.25 * (x0[i] - x90[i] + x180[i] - x270[i]);
    h3[i] = 0.25 * (a + hd[i]);
  }
}

}  // namespace basintwin::analysis
