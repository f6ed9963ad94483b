// Internal to engine/analysis: the per-thread FFT with its plan cache, and record padding to
// a fast FFT length. Not part of the public interface.
#pragma once

#include <algorithm>
#include <cmath>
#include <complex>
#include <memory>
#include <span>
#include <unordered_map>
#include <vector>

#include "engine/analysis/fft.hpp"
#include "engine/analysis/spectral.hpp"

namespace basintwin::analysis::detail {

// Real <-> half-spectrum FFT with one plan per length, reused on every call: the mixed-radix
// RealFftPlan (fft.hpp) for even lengths whose half has no prime factor above 5 (every
// length the analysis pads to), Bluestein's chirp-z transform for any other length (a 60 s
// record at 200 Hz with both ends is 12001 = 11 x 1091 samples).
class Fft {
 public:
  Fft();
  // spectrum gets x.size()/2 + 1 bins, unscaled (sum x_j e^{-2 pi i jk/n}).
  void forward(std::span<const double> x, std::vector<std::complex<double>>& spectrum);
  // Inverse of forward, scaled by 1/n; x.size() is n.
  void inverse(const std::vector<std::complex<double>>& spectrum, std::span<double> x);

  // The direct low-bin transform of length n, shared: a filter prepared on this thread hands
  // it to the threads that apply it.
  std::shared_ptr<const LowBinDft> low_bin_plan(std::size_t n);

 private:
  RealFftPlan& plan(std::size_t n);
  BluesteinFftPlan& any_length_plan(std::size_t n);

  std::unordered_map<std::size_t, std::unique_ptr<RealFftPlan>> plans_;
  std::unordered_map<std::size_t, std::unique_ptr<BluesteinFftPlan>> any_length_plans_;
  std::unordered_map<std::size_t, std::shared_ptr<const LowBinDft>> low_bin_plans_;
  std::vector<double> re_, im_, out_re_, out_im_;
};

// The calling thread's FFT.
Fft& thread_fft();

// x itself when its length is fast, else x padded into buffer (see spectral.hpp).
std::span<const double> padded(std::span<const double> x, std::vector<double>& buffer);
// The padding alone: the m - x.size() samples padded() appends (m = fft_length_for(x.size())).
void padding(std::span<const double> x, std::size_t m, std::vector<double>& tail);

// hilbert_transform(x) and envelope(x) (spectral.hpp) into out (as long as x).
void hilbert_into(std::span<const double> x, std::span<double> out);
void envelope_into(std::span<const double> x, std::span<double> out);

// peak_frequency(amplitude_spectrum(x, dt)) (rectangular window), bit for bit, without
// building the spectrum's arrays: the transform goes to a per-thread buffer.
double peak_frequency_of(std::span<const double> x, double dt);

// A zero-phase filter for records of n samples spaced dt: the real gain G(f) on the bins of
// the padded length m = fft_length_for(n), the record padded as padded() does. When G
// vanishes from a bin K on and K is below the measured break-even 1.7 log2(m) (fft.hpp), apply()
// uses LowBinDft (K bins forward and back, directly); otherwise the real FFT. Both compute
// the same sums and agree to round-off. apply() is const and, on the direct path, allocates
// nothing but the padding, so one filter serves several threads.
class RealGainFilter {
 public:
  enum class Path {
    kCheapest,  // direct below the break-even, else FFT
    kDirect,    // direct whenever LowBinDft can take K bins (tests)
    kFft,       // always the FFT (tests)
  };
  // gain(f) must be 0 for every f > support_hz.
  template <typename Gain>
  RealGainFilter(std::size_t n, double dt, const Gain& gain, double support_hz,
                 Path path = Path::kCheapest)
      : n_(n) {
    m_ = fft_length_for(n);
    if (n_ == 0) return;
    const double df = 1.0 / (static_cast<double>(m_) * dt);
    const std::size_t half = m_ / 2;
    std::size_t bins = 0;
    for (std::size_t k = 0; k <= half; ++k) {
      const double f = static_cast<double>(k) * df;
      if (f > support_hz) break;
      gain_.push_back(gain(f));
      if (gain_.back() != 0.0) bins = k + 1;
    }
    gain_.resize(bins);
    const bool possible = m_ >= 2 && bins <= std::min(LowBinDft::kMaxBins, (m_ - 1) / 2 + 1);
    const bool cheaper = static_cast<double>(bins) <= 1.7 * std::log2(static_cast<double>(m_));
    if (possible && (path == Path::kDirect || (path == Path::kCheapest && cheaper))) {
      direct_ = thread_fft().low_bin_plan(m_);
    }
  }
  std::size_t size() const { return n_; }
  std::size_t bins() const { return gain_.size(); }  // K: the gain is 0 from bin K on
  bool direct() const { return direct_ != nullptr; }
  // out = the filtered x (all three n long; x free of NaN); with rest, also rest = x - out.
  void apply(std::span<const double> x, std::span<double> out, double* rest = nullptr) const;

 private:
  std::size_t n_ = 0, m_ = 0;
  std::vector<double> gain_;  // G(k df), k < K
  std::shared_ptr<const LowBinDft> direct_;
};

}  // namespace basintwin::analysis::detail
