#include "engine/analysis/spectral.hpp"

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <string>

#include "engine/analysis/fft_detail.hpp"

namespace basintwin::analysis {

namespace detail {

Fft& thread_fft() {
  thread_local Fft fft;
  return fft;
}

Fft::Fft() = default;

namespace {
// A thread meets only a handful of record lengths; the caches are emptied rather than grown
// past this on a stream of differently sized inputs.
constexpr std::size_t kMaxCachedPlans = 16;

template <typename Plan>
Plan& cached(std::unordered_map<std::size_t, std::unique_ptr<Plan>>& plans, std::size_t n) {
  auto it = plans.find(n);
  if (it != plans.end()) return *it->second;
  if (plans.size() >= kMaxCachedPlans) plans.clear();
  return *plans.emplace(n, std::make_unique<Plan>(n)).first->second;
}
}  // namespace

RealFftPlan& Fft::plan(std::size_t n) { return cached(plans_, n); }
std::shared_ptr<const LowBinDft> Fft::low_bin_plan(std::size_t n) {
  auto it = low_bin_plans_.find(n);
  if (it != low_bin_plans_.end()) return it->second;
  if (low_bin_plans_.size() >= kMaxCachedPlans) low_bin_plans_.clear();
  return low_bin_plans_.emplace(n, std::make_shared<const LowBinDft>(n)).first->second;
}
BluesteinFftPlan& Fft::any_length_plan(std::size_t n) { return cached(any_length_plans_, n); }

void Fft::forward(std::span<const double> x, std::vector<std::complex<double>>& spectrum) {
  const std::size_t n = x.size();
  if (RealFftPlan::supports(n)) {
    plan(n).forward(x, spectrum);
    return;
  }
  re_.assign(x.begin(), x.end());
  im_.assign(n, 0.0);
  out_re_.resize(n);
  out_im_.resize(n);
  any_length_plan(n).forward({re_.data(), im_.data()}, {out_re_.data(), out_im_.data()});
  spectrum.resize(n / 2 + 1);
  for (std::size_t k = 0; k < spectrum.size(); ++k) spectrum[k] = {out_re_[k], out_im_[k]};
  // A real signal's DC (and, for even n, Nyquist) bin is real; drop the round-off.
  spectrum[0].imag(0.0);
  if (n % 2 == 0) spectrum[n / 2].imag(0.0);
}

void Fft::inverse(const std::vector<std::complex<double>>& spectrum, std::span<double> x) {
  const std::size_t n = x.size();
  if (RealFftPlan::supports(n)) {
    plan(n).inverse(spectrum, x);
    return;
  }
  // The full Hermitian spectrum from its first half: X_{n-k} = conj(X_k).
  re_.resize(n);
  im_.resize(n);
  out_re_.resize(n);
  out_im_.resize(n);
  const std::size_t half = n / 2;
  for (std::size_t k = 0; k <= half && k < n; ++k) {
    re_[k] = spectrum[k].real();
    im_[k] = spectrum[k].imag();
  }
  im_[0] = 0.0;
  if (n % 2 == 0) im_[half] = 0.0;
  for (std::size_t k = half + 1; k < n; ++k) {
    re_[k] = re_[n - k];
    im_[k] = -im_[n - k];
  }
  any_length_plan(n).backward({re_.data(), im_.data()}, {out_re_.data(), out_im_.data()});
  const double scale = 1.0 / static_cast<double>(n);
  for (std::size_t j = 0; j < n; ++j) x[j] = out_re_[j] * scale;
}

namespace {
// Straight line from x[n-1] back to x[0], end points excluded: a continuous periodic extension.
void write_padding(std::span<const double> x, std::size_t m, double* tail) {
  const std::size_t n = x.size();
  const double from = x[n - 1], to = x[0];
  const double steps = static_cast<double>(m - n + 1);
  for (std::size_t j = 0; j < m - n; ++j) {
    tail[j] = from + (to - from) * static_cast<double>(j + 1) / steps;
  }
}
}  // namespace

std::span<const double> padded(std::span<const double> x, std::vector<double>& buffer) {
  const std::size_t n = x.size();
  const std::size_t m = fft_length_for(n);
  if (m == n) return x;
  buffer.assign(x.begin(), x.end());
  buffer.resize(m);
  write_padding(x, m, buffer.data() + n);
  return buffer;
}

void padding(std::span<const double> x, std::size_t m, std::vector<double>& tail) {
  tail.resize(m - x.size());
  if (!tail.empty()) write_padding(x, m, tail.data());
}

void hilbert_into(std::span<const double> x, std::span<double> out) {
  if (out.size() != x.size()) {
    throw std::invalid_argument("hilbert_into: " + std::to_string(x.size()) + " samples in, " +
                                std::to_string(out.size()) + " out");
  }
  if (x.size() < 2) {
    std::fill(out.begin(), out.end(), 0.0);
    return;
  }
  // Per-thread buffers, reused: a summary or a four-phase set transforms one record length
  // many times.
  thread_local std::vector<double> pad, result;
  thread_local std::vector<std::complex<double>> spectrum;
  const auto padded_x = padded(x, pad);
  const std::size_t m = padded_x.size();
  auto& fft = thread_fft();
  fft.forward(padded_x, spectrum);
  // Bins 1 .. ceil(m/2)-1 hold positive frequencies; their negative twins are implied by the
  // half-spectrum inverse, so multiplying by -i here gives +i on the twins.
  spectrum[0] = 0.0;
  if (m % 2 == 0) spectrum[m / 2] = 0.0;
  const std::complex<double> minus_i(0.0, -1.0);
  for (std::size_t k = 1; k < spectrum.size(); ++k) {
    if (m % 2 == 0 && k == m / 2) break;
    spectrum[k] *= minus_i;
  }
  if (m == x.size()) {
    fft.inverse(spectrum, out);
  } else {
    result.resize(m);
    fft.inverse(spectrum, result);
    std::copy(result.begin(), result.begin() + static_cast<std::ptrdiff_t>(x.size()), out.begin());
  }
}

void envelope_into(std::span<const double> x, std::span<double> out) {
  hilbert_into(x, out);
  // sqrt(x^2 + h^2) rather than std::hypot (ten times slower here): they differ by an ulp;
  // only |x| above 1e154 would overflow.
  for (std::size_t i = 0; i < x.size(); ++i) out[i] = std::sqrt(x[i] * x[i] + out[i] * out[i]);
}

double peak_frequency_of(std::span<const double> x, double dt) {
  if (x.empty()) throw std::invalid_argument("peak_frequency_of: the record is empty");
  thread_local std::vector<std::complex<double>> spectrum;
  thread_fft().forward(x, spectrum);
  // amplitude_spectrum's amplitude, and peak_frequency's choice: the first largest above DC.
  const std::size_t n = x.size();
  const double coherent_sum = static_cast<double>(n);
  std::size_t best = 0;
  double best_amplitude = 0.0;
  for (std::size_t k = 1; k < spectrum.size(); ++k) {
    const bool single = n % 2 == 0 && k == n / 2;
    const double amplitude = (single ? 1.0 : 2.0) * std::abs(spectrum[k]) / coherent_sum;
    if (best == 0 || amplitude > best_amplitude) {
      best = k;
      best_amplitude = amplitude;
    }
  }
  const double df = 1.0 / (static_cast<double>(n) * dt);
  return best == 0 ? 0.0 : static_cast<double>(best) * df;
}

void RealGainFilter::apply(std::span<const double> x, std::span<double> out, double* rest) const {
  if (x.size() != n_ || out.size() != n_) {
    throw std::invalid_argument("RealGainFilter::apply: " + std::to_string(x.size()) +
                                " samples in, " + std::to_string(out.size()) +
                                " out, for a filter of " + std::to_string(n_));
  }
  if (n_ == 0) return;
  const std::size_t bins = gain_.size();
  if (direct_) {
    std::vector<double> tail;  // m - n samples: a few hundred at most for the usual lengths
    padding(x, m_, tail);
    double re[LowBinDft::kMaxBins], im[LowBinDft::kMaxBins];
    direct_->forward(x, tail, bins, re, im);
    for (std::size_t k = 0; k < bins; ++k) {
      re[k] *= gain_[k];
      im[k] *= gain_[k];
    }
    direct_->inverse(re, im, bins, out, x.data(), rest);
    return;
  }
  // The full spectrum; the spectrum and padding buffers are per thread and reused.
  thread_local std::vector<double> pad, result;
  thread_local std::vector<std::complex<double>> spectrum;
  std::span<const double> padded_x = x;
  if (m_ != n_) {
    pad.assign(x.begin(), x.end());
    pad.resize(m_);
    write_padding(x, m_, pad.data() + n_);
    padded_x = pad;
  }
  auto& fft = thread_fft();
  fft.forward(padded_x, spectrum);
  for (std::size_t k = 0; k < spectrum.size(); ++k) {
    const double g = k < bins ? gain_[k] : 0.0;
    if (g != 1.0) spectrum[k] *= g;
  }
  if (m_ == n_) {
    fft.inverse(spectrum, out);
  } else {
    result.resize(m_);
    fft.inverse(spectrum, result);
    std::copy(result.begin(), result.begin() + static_cast<std::ptrdiff_t>(n_), out.begin());
  }
  if (rest != nullptr) {
    for (std::size_t j = 0; j < n_; ++j) rest[j] = x[j] - out[j];
  }
}

}  // namespace detail

namespace {

void require_dt(double dt, const char* function) {
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument(std::string(function) + ": dt = " + std::to_string(dt) +
                                " s; the sampling interval must be a positive finite number");
  }
}

void require_no_nan(std::span<const double> x, const char* function) {
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isnan(x[i])) {
      throw std::invalid_argument(std::string(function) + ": sample " + std::to_string(i) +
                                  " is NaN; remove or fill gaps before spectral analysis");
    }
  }
}

// Multiplies the spectrum of x by gain(f) (zero above support_hz) and transforms back: a
// zero-phase filter (detail::RealGainFilter).
template <typename Gain>
std::vector<double> apply_real_gain(std::span<const double> x, double dt, const Gain& gain,
                                    double support_hz) {
  std::vector<double> out(x.size());
  detail::RealGainFilter(x.size(), dt, gain, support_hz).apply(x, out);
  return out;
}

}  // namespace

bool is_fast_fft_length(std::size_t n) {
  if (n == 0) return false;
  for (std::size_t p : {2u, 3u, 5u}) {
    while (n % p == 0) n /= p;
  }
  return n == 1;
}

std::size_t fft_length_for(std::size_t n) {
  if (n == 0 || is_fast_fft_length(n)) return n;
  std::size_t m = (n / 4 + 1) * 4;
  while (!is_fast_fft_length(m)) m += 4;
  return m;
}

AmplitudeSpectrum amplitude_spectrum(std::span<const double> x, double dt, Window window) {
  require_dt(dt, "amplitude_spectrum");
  if (x.empty()) throw std::invalid_argument("amplitude_spectrum: the record is empty");
  require_no_nan(x, "amplitude_spectrum");
  const std::size_t n = x.size();
  std::vector<double> windowed(x.begin(), x.end());
  double coherent_sum = static_cast<double>(n);
  if (window == Window::kHann) {
    coherent_sum = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      const double w = 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * static_cast<double>(j) /
                                             static_cast<double>(n)));
      windowed[j] *= w;
      coherent_sum += w;
    }
  }
  std::vector<std::complex<double>> spectrum;
  detail::thread_fft().forward(windowed, spectrum);
  AmplitudeSpectrum out;
  out.record_length = n;
  out.df = 1.0 / (static_cast<double>(n) * dt);
  out.frequency_hz.resize(spectrum.size());
  out.amplitude.resize(spectrum.size());
  for (std::size_t k = 0; k < spectrum.size(); ++k) {
    const bool single = k == 0 || (n % 2 == 0 && k == n / 2);  // DC and Nyquist have no twin
    out.frequency_hz[k] = static_cast<double>(k) * out.df;
    out.amplitude[k] = (single ? 1.0 : 2.0) * std::abs(spectrum[k]) / coherent_sum;
  }
  return out;
}

double mean_square_from_spectrum(const AmplitudeSpectrum& s) {
  double sum = 0.0;
  const std::size_t n = s.record_length;
  for (std::size_t k = 0; k < s.amplitude.size(); ++k) {
    const bool single = k == 0 || (n % 2 == 0 && k == n / 2);
    sum += (single ? 1.0 : 0.5) * s.amplitude[k] * s.amplitude[k];
  }
  return sum;
}

double peak_frequency(const AmplitudeSpectrum& s) {
  std::size_t best = 0;
  for (std::size_t k = 1; k < s.amplitude.size(); ++k) {
    if (best == 0 || s.amplitude[k] > s.amplitude[best]) best = k;
  }
  return best == 0 ? 0.0 : s.frequency_hz[best];
}

std::vector<double> hilbert_transform(std::span<const double> x) {
  std::vector<double> out(x.size());
  detail::hilbert_into(x, out);
  return out;
}

std::vector<double> envelope(std::span<const double> x) {
  std::vector<double> out(x.size());
  detail::envelope_into(x, out);
  return out;
}

double LowPassGain::support_hz() const {
  return transition_width_hz > 0.0 ? cutoff_hz + 0.5 * transition_width_hz : cutoff_hz;
}

double LowPassGain::operator()(double f) const {
  const double half = 0.5 * transition_width_hz;
  if (half <= 0.0) return f <= cutoff_hz ? 1.0 : 0.0;
  if (f <= cutoff_hz - half) return 1.0;
  if (f >= cutoff_hz + half) return 0.0;
  return 0.5 * (1.0 + std::cos(std::numbers::pi * (f - (cutoff_hz - half)) / transition_width_hz));
}

namespace {
void require_gain(const LowPassGain& g, const char* function) {
  if (!(g.cutoff_hz >= 0.0) || !std::isfinite(g.cutoff_hz)) {
    throw std::invalid_argument(std::string(function) + ": cutoff_hz = " +
                                std::to_string(g.cutoff_hz) + "; must be a finite number >= 0");
  }
  if (!(g.transition_width_hz >= 0.0) || !std::isfinite(g.transition_width_hz)) {
    throw std::invalid_argument(std::string(function) +
                                ": transition_width_hz = " + std::to_string(g.transition_width_hz) +
                                "; must be a finite number >= 0");
  }
}
}  // namespace

std::vector<double> low_pass(std::span<const double> x, double dt, LowPassGain gain) {
  require_dt(dt, "low_pass");
  require_gain(gain, "low_pass");
  require_no_nan(x, "low_pass");
  return apply_real_gain(x, dt, gain, gain.support_hz());
}

std::vector<double> band_pass(std::span<const double> x, double dt, double low_edge_hz,
                              double high_edge_hz, double transition_width_hz) {
  require_dt(dt, "band_pass");
  const LowPassGain high{high_edge_hz, transition_width_hz};
  const LowPassGain low{low_edge_hz, transition_width_hz};
  require_gain(high, "band_pass (high edge)");
  require_gain(low, "band_pass (low edge)");
  if (!(high_edge_hz > low_edge_hz)) {
    throw std::invalid_argument("band_pass: high_edge_hz = " + std::to_string(high_edge_hz) +
                                " must exceed low_edge_hz = " + std::to_string(low_edge_hz));
  }
  require_no_nan(x, "band_pass");
  const bool keep_mean = low_edge_hz == 0.0;
  return apply_real_gain(
      x, dt, [&](double f) { return high(f) - (keep_mean ? 0.0 : low(f)); }, high.support_hz());
}

}  // namespace basintwin::analysis
