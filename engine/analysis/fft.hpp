// Mixed-radix FFT plans for the analysis library: a Stockham autosort transform with radix
// 4, 2, 3 and 5 butterflies and precomputed twiddles, and a real-input transform of even
// length n built on the complex transform of length n/2. Internal to engine/analysis (the
// public interface is spectral.hpp); kept in its own header so that it is tested directly.
//
// Conventions: forward X_k = sum_j x_j e^{-2 pi i jk/n}, unscaled; inverse carries the 1/n.
// Lengths: the complex plan takes n whose prime factors are 2, 3 and 5 only (supports()); the
// real plan takes even n with n/2 such a length. Other lengths use the fallback in Fft.
#pragma once

#include <complex>
#include <cstddef>
#include <span>
#include <vector>

namespace basintwin::analysis::detail {

// Data are in split form (real parts in one array, imaginary parts in another) so that the
// butterflies are plain loops over contiguous doubles, which the compiler vectorises; the
// stage kernels are built twice (AVX2 and baseline x86-64) and picked at load time.
class ComplexFftPlan {
 public:
  // n > 0 with no prime factor above 5; std::invalid_argument otherwise.
  explicit ComplexFftPlan(std::size_t n);
  static bool supports(std::size_t n);
  std::size_t size() const { return n_; }

  // Split complex arrays of n values each.
  struct Split {
    double* re;
    double* im;
  };
  struct ConstSplit {
    const double* re;
    const double* im;
  };
  // out = DFT(in) (forward, e^{-i}) or the unscaled inverse sum (e^{+i}). out and work must
  // not overlap in or each other; in is left unchanged.
  void forward(ConstSplit in, Split out, Split work) const;
  void backward(ConstSplit in, Split out, Split work) const;

 private:
  struct Stage {
    int radix;
    std::size_t m;  // sub-transform length after this stage (n_stage / radix)
    std::size_t s;  // stride: number of interleaved sub-transforms before this stage
    // Twiddles e^{-2 pi i q r / (m * radix)} for 1 <= r < radix, q < m, at (r - 1) * m + q.
    std::vector<double> twiddle_re, twiddle_im;
  };
  void run(bool inverse, ConstSplit in, Split out, Split work) const;

  std::size_t n_;
  std::vector<Stage> stages_;
};

// The DFT of any length n >= 1 by Bluestein's chirp-z identity jk = (j^2 + k^2 - (k - j)^2)/2:
// X_k = w_k sum_j (x_j w_j) conj(w_{k-j}) with w_m = e^{-i pi m^2 / n}, a convolution done
// with ComplexFftPlan of a 2-3-5 length m >= 2n - 1. About three transforms of length m per
// call, against O(n p) for the generic radix-p pass a large prime factor p needs otherwise.
class BluesteinFftPlan {
 public:
  explicit BluesteinFftPlan(std::size_t n);  // n >= 1
  std::size_t size() const { return n_; }
  // Unscaled forward (e^{-i}) and inverse-sum (e^{+i}) transforms of n split values.
  void forward(ComplexFftPlan::ConstSplit in, ComplexFftPlan::Split out);
  void backward(ComplexFftPlan::ConstSplit in, ComplexFftPlan::Split out);

 private:
  std::size_t n_, m_;
  ComplexFftPlan plan_;
  std::vector<double> chirp_re_, chirp_im_;    // w_j, j < n
  std::vector<double> kernel_re_, kernel_im_;  // DFT_m of b, b_j = conj(w_|j|) circularly
  std::vector<double> a_re_, a_im_, f_re_, f_im_, work_re_, work_im_, in_im_;
};

// The first bins of a real record's DFT, and a real record synthesised from its first bins,
// by direct sums over precomputed roots, for spectral filters whose gain vanishes above a few
// bins: K bins cost 4 K n multiply-adds, against O(n log n) for a full forward and inverse
// transform. Measured on the 2-core AMD EPYC (AVX-512) at n = 12,288: 16 bins 59 us, 22 bins
// 75 us, 39 bins 136 us, against 77 us for the real FFT forward and inverse; so it pays below
// about 1.7 log2(n) bins (23 here; RealGainFilter chooses): a 60 s record's split at
// fp = 0.3 Hz (23 bins) but not at the benchmark's 0.5 Hz (39 bins).
// Both directions run in blocks of kBlock samples, with e^{-2 pi i jk/n} for j = b kBlock + r
// taken as (root of b kBlock k) x (root of r k) from two tables, each entry rounded once from
// an exactly reduced angle; the error is that of a sum of n products (no recurrence).
// forward and inverse are const and allocate nothing, so one plan serves several threads.
class LowBinDft {
 public:
  static constexpr std::size_t kMaxBins = 64;
  static constexpr std::size_t kBlock = 64;

  explicit LowBinDft(std::size_t n);  // n >= 2
  std::size_t size() const { return n_; }
  // Bins a call may ask for: kMaxBins, or fewer so that every bin lies below Nyquist
  // (2 (K - 1) < n).
  std::size_t max_bins() const { return max_bins_; }

  // X_k = sum_j x_j e^{-2 pi i jk/n} for k < bins, unscaled, x being head followed by tail
  // (head.size() + tail.size() == n; the tail carries a record's padding).
  void forward(std::span<const double> head, std::span<const double> tail, std::size_t bins,
               double* re, double* im) const;
  // y_j = (1/n) (Re Y_0 + 2 sum_{1 <= k < bins} Re(Y_k e^{+2 pi i jk/n})) for j < y.size() <= n:
  // RealFftPlan::inverse of a half spectrum that is zero from bin `bins` on. With rest given
  // (as long as y), also rest_j = base_j - y_j.
  void inverse(const double* re, const double* im, std::size_t bins, std::span<double> y,
               const double* base = nullptr, double* rest = nullptr) const;

 private:
  std::size_t n_, max_bins_, blocks_;
  // cos and sin of 2 pi r k / n: by_r_[r * kMaxBins + k] and by_k_[k * kBlock + r].
  std::vector<double> cos_by_r_, sin_by_r_, cos_by_k_, sin_by_k_;
  // cos and sin of 2 pi (b kBlock k mod n) / n at b * kMaxBins + k.
  std::vector<double> block_cos_, block_sin_;
};

class RealFftPlan {
 public:
  // n even with supports(n / 2); std::invalid_argument otherwise.
  explicit RealFftPlan(std::size_t n);
  static bool supports(std::size_t n);
  std::size_t size() const { return n_; }

  // spectrum gets n/2 + 1 bins, unscaled.
  void forward(std::span<const double> x, std::vector<std::complex<double>>& spectrum);
  // Inverse of forward, scaled by 1/n; spectrum holds n/2 + 1 bins, x is n long. The imaginary
  // parts of the DC and Nyquist bins are ignored (a real signal has none).
  void inverse(std::span<const std::complex<double>> spectrum, std::span<double> x);

 private:
  std::size_t n_;
  ComplexFftPlan half_;
  std::vector<double> rotation_re_, rotation_im_;  // e^{-2 pi i k / n}, k < n/2
  std::vector<double> z_re_, z_im_, out_re_, out_im_, work_re_, work_im_;
};

}  // namespace basintwin::analysis::detail
