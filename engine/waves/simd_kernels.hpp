// Internal to engine/waves: the hot loops of WaveField::sample and of sincos_array with
// explicit SIMD lanes (xsimd batches of four doubles, AVX2 + FMA), compiled in their own file
// (simd_kernels_avx2.cpp, -mavx2 -mfma -ffp-contract=off) and chosen at run time on CPUs that
// have AVX2 and FMA. Every kernel computes the same operations in the same order as the
// scalar code it replaces (separate multiplies and adds, no contraction; lanes run across
// independent sums, never across the terms of one sum), so its results are bit for bit those
// of the scalar path: the lanes change the speed, not the numbers.
#pragma once

#include <cstddef>

namespace basintwin::waves::detail {

// True when the CPU has AVX2 and FMA and this build has the kernels (x86-64 with GCC or
// Clang). The functions below may only be called when it is true.
bool cpu_has_simd_kernels();
// cpu_has_simd_kernels() unless a ScalarKernelsScope lives on this thread: whether
// WaveField::sample uses first_order_sums and second_order_sums.
bool simd_kernels_available();

// For tests: while an instance lives, simd_kernels_available() is false on this thread, so
// that the scalar loops of WaveField::sample (with the vector sincos_array, which does not
// look at this) can be compared with the kernels.
class ScalarKernelsScope {
 public:
  ScalarKernelsScope();
  ~ScalarKernelsScope();
  ScalarKernelsScope(const ScalarKernelsScope&) = delete;
  ScalarKernelsScope& operator=(const ScalarKernelsScope&) = delete;

 private:
  bool previous_;
};

// The AVX2 sincos of sincos_array (sincos.hpp): n arguments with |x| <= kSincosVectorLimit.
void sincos_avx2(const double* x, double* s, double* c, std::size_t n);

// Second order at one point and time from its bin amplitudes. coef holds 16 doubles per bin
// j < n_bins: the real parts of (u, v, w, eta)_j, their imaginary parts, the real parts of
// (u, v, w, phi)_j, their imaginary parts. With the time factors w_j = wr_j + i wi_j and
// d_j = (0 - i two_pi_df j) w_j (the time derivative), out[0..3] = sum_j Re((u, v, w, eta)_j
// w_j) and out[4..7] = sum_j Re((u, v, w, phi)_j d_j), each summed in increasing j from 0.
void second_order_sums(const double* coef, std::size_t n_bins, const double* wr, const double* wi,
                       double two_pi_df, double* out);

// First order at one point and time on the (direction, frequency) grid of a sea: cells
// c = d * n_freq + f (n_freq a multiple of 4), per cell the wave vector kx, ky, the phase, the
// bin frequency omega, the amplitude a and the factors g kx / omega, g ky / omega,
// g k / omega and k (an empty cell has a = 0). With phi_c = ((kx x + ky y) + phase) -
// omega t, cr = a cos phi_c and ci = a sin phi_c, sums[q * n_freq + f] for q = 0..6 are the
// sums over d (in increasing d from 0) of cr, gkx/omega cr, gky/omega cr, gk/omega ci,
// kx ci, ky ci and k cr. The sines and cosines are those of sincos_avx2.
struct FirstOrderCells {
  const double *kx, *ky, *phase, *omega, *amplitude, *gkx_over_omega, *gky_over_omega,
      *gk_over_omega, *k;
  std::size_t n_directions = 0, n_freq = 0;
};
void first_order_sums(const FirstOrderCells& cells, double x, double y, double t, double* sums);

}  // namespace basintwin::waves::detail
