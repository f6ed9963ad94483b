// Internal to engine/waves: the hot loops of WaveField::sample and of sincos_array with
// explicit SIMD lanes (xsimd batches of four doubles, AVX2 + FMA), compiled in their own file
// (simd_kernels_avx2.cpp, -mavx2 -mfma -ffp-contract=off) and chosen at run time on CPUs that
// have AVX2 and FMA. sincos_avx2 computes the scalar intrinsics' operations in their order:
// its results are bit for bit those of the AVX2 code it replaced. The others fuse multiplies
// and adds, factor per-frequency constants out of the sums, sum in lanes and take the
// exponentials from xsimd: they differ from the scalar loops of WaveField at round-off
// (wave_field_test bounds the difference at 1e-13 of each quantity's largest value).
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

// Second order at one point and time from its bin amplitudes. coef holds 10 doubles per bin
// j < n_bins: the real parts of (u, v, w, eta)_j, their imaginary parts, then the real and
// imaginary part of phi_j. With the time factors w_j = wr_j + i wi_j and omega_j = two_pi_df
// j: out[0..3] = sum_j Re((u, v, w, eta)_j w_j) (the values), out[4..6] = sum_j omega_j
// Im((u, v, w)_j w_j) and out[7] = sum_j omega_j Im(phi_j w_j) (the time derivatives: d/dt
// e^{-i omega t} = -i omega e^{-i omega t}).
inline constexpr std::size_t kSecondOrderLanes = 10;
void second_order_sums(const double* coef, std::size_t n_bins, const double* wr, const double* wi,
                       double two_pi_df, double* out);

// First order at one point and time on the (direction, frequency) grid of a sea: cells
// c = d * n_freq + f (n_freq a multiple of 4), per cell the wave vector kx, ky, the phase, the
// bin frequency omega and the amplitude a, a kx and a ky (an empty cell has a = 0). With
// phi_c = kx x + ky y + phase - omega t (fused) and its sine and cosine from the polynomial of
// sincos_avx2, sums[q * n_freq + f] for q = 0..5 are the sums over d of a cos, a sin,
// a kx cos, a ky cos, a kx sin and a ky sin.
struct FirstOrderCells {
  const double *kx, *ky, *phase, *omega, *amplitude, *a_kx, *a_ky;
  std::size_t n_directions = 0, n_freq = 0;
  // The largest |kx|, |ky|, |phase| and omega over the cells: while they bound every phase
  // below kSincosVectorLimit / 2 the sines and cosines come from a shorter polynomial (two-part
  // reduction, degrees 15 and 16: within the Airy test's 1e-12 and the kernel test's 1e-13).
  double max_abs_kx = 0.0, max_abs_ky = 0.0, max_abs_phase = 0.0, max_omega = 0.0;
};
inline constexpr std::size_t kFirstOrderSums = 6;
void first_order_sums(const FirstOrderCells& cells, double x, double y, double t, double* sums);

// The first-order kinematics from those sums and the depth profiles of each frequency at the
// (stretched) depth ze <= 0: with up = e^{k ze} (xsimd::exp, within one unit in the last place
// of libm), down = e^{-2kh} / up (= e^{-k (ze + 2 h)}, taken directly where up underflows),
// cz = (up + down) depth_factor, sz = (up - down) depth_factor, and per frequency
// gw = g / omega: out = (u_x, u_y, u_z, a_x, a_y, a_z, p) = sums over f of
// (cz gw Σa kx cos, cz gw Σa ky cos, sz gw k Σa sin, g cz Σa kx sin, g cz Σa ky sin,
// -g sz k Σa cos, rho g cz Σa cos). Each per-frequency array (k, depth_factor =
// 1 / (1 + e^{-2kh}), e2kh = e^{-2kh}, g_over_omega) has n_freq entries (zero in the padding);
// sums is laid out as first_order_sums writes it.
struct FrequencyProfiles {
  const double *k, *depth_factor, *e2kh, *g_over_omega;
  std::size_t n_freq = 0;
};
void first_order_profiles(const FrequencyProfiles& freq, const double* sums, double ze,
                          double depth, double g, double rho, double* out);

// Rotating phasors: for i < n_steps, out[i] = sum_q Re c_q (summed in lanes), then
// c_q *= r_q (fused). cr, ci (updated in place), rr and ri have n entries, n a multiple of 4
// (pad with c = 0).
void rotate_and_sum(double* cr, double* ci, const double* rr, const double* ri, std::size_t n,
                    std::size_t n_steps, double* out);

}  // namespace basintwin::waves::detail
