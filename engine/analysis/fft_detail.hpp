// Internal to engine/analysis: the per-thread FFT with its plan cache, and record padding to
// a fast FFT length. Not part of the public interface.
#pragma once

#include <unsupported/Eigen/FFT>

#include <complex>
#include <span>
#include <vector>

namespace basintwin::analysis::detail {

// Real <-> half-spectrum FFT; kissfft keeps one plan per length, reused on every call.
class Fft {
 public:
  Fft();
  // spectrum gets x.size()/2 + 1 bins, unscaled (sum x_j e^{-2 pi i jk/n}).
  void forward(std::span<const double> x, std::vector<std::complex<double>>& spectrum);
  // Inverse of forward, scaled by 1/n; x.size() is n.
  void inverse(const std::vector<std::complex<double>>& spectrum, std::span<double> x);

 private:
  Eigen::FFT<double> impl_;
};

// The calling thread's FFT.
Fft& thread_fft();

// x itself when its length is fast, else x padded into buffer (see spectral.hpp).
std::span<const double> padded(std::span<const double> x, std::vector<double>& buffer);

}  // namespace basintwin::analysis::detail
