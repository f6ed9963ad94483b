// Internal to engine/analysis: the per-thread FFT with its plan cache, and record padding to
// a fast FFT length. Not part of the public interface.
#pragma once

#include <unsupported/Eigen/FFT>

#include <complex>
#include <memory>
#include <span>
#include <unordered_map>
#include <vector>

#include "engine/analysis/fft.hpp"

namespace basintwin::analysis::detail {

// Real <-> half-spectrum FFT with one plan per length, reused on every call: the mixed-radix
// RealFftPlan (fft.hpp) for even lengths whose half has no prime factor above 5 (every
// length the analysis pads to), Eigen's kissfft for any other length.
class Fft {
 public:
  Fft();
  // spectrum gets x.size()/2 + 1 bins, unscaled (sum x_j e^{-2 pi i jk/n}).
  void forward(std::span<const double> x, std::vector<std::complex<double>>& spectrum);
  // Inverse of forward, scaled by 1/n; x.size() is n.
  void inverse(const std::vector<std::complex<double>>& spectrum, std::span<double> x);

 private:
  RealFftPlan& plan(std::size_t n);

  Eigen::FFT<double> fallback_;
  std::unordered_map<std::size_t, std::unique_ptr<RealFftPlan>> plans_;
};

// The calling thread's FFT.
Fft& thread_fft();

// x itself when its length is fast, else x padded into buffer (see spectral.hpp).
std::span<const double> padded(std::span<const double> x, std::vector<double>& buffer);

}  // namespace basintwin::analysis::detail
