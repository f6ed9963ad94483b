// Internal to engine/analysis: the per-thread FFT with its plan cache, and record padding to
// a fast FFT length. Not part of the public interface.
#pragma once

#include <complex>
#include <memory>
#include <span>
#include <unordered_map>
#include <vector>

#include "engine/analysis/fft.hpp"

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

 private:
  RealFftPlan& plan(std::size_t n);
  BluesteinFftPlan& any_length_plan(std::size_t n);

  std::unordered_map<std::size_t, std::unique_ptr<RealFftPlan>> plans_;
  std::unordered_map<std::size_t, std::unique_ptr<BluesteinFftPlan>> any_length_plans_;
  std::vector<double> re_, im_, out_re_, out_im_;
};

// The calling thread's FFT.
Fft& thread_fft();

// x itself when its length is fast, else x padded into buffer (see spectral.hpp).
std::span<const double> padded(std::span<const double> x, std::vector<double>& buffer);

}  // namespace basintwin::analysis::detail
