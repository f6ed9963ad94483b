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

// Second order at one point and time from its bin amplitudes. coef holds the bins in blocks of
// four (kSecondOrderBlock bins, n_bins rounded up, zero padding): per block the real parts of
// (u, v, w, eta) of each of its four bins, then their imaginary parts, bin after bin (eight
// doubles per bin), then the four bins' real parts of phi and their imaginary parts
// (kSecondOrderBlockDoubles = 40 doubles a block). wr and wi hold the time factors of n_bins
// rounded up to four (zero padding). With w_j = wr_j + i wi_j and omega_j = two_pi_df j:
// out[0..3] = sum_j Re((u, v, w, eta)_j w_j) (the values), out[4..6] = sum_j omega_j
// Im((u, v, w)_j w_j) and out[7] = sum_j omega_j Im(phi_j w_j) (the time derivatives: d/dt
// e^{-i omega t} = -i omega e^{-i omega t}).
inline constexpr std::size_t kSecondOrderBlock = 4;
inline constexpr std::size_t kSecondOrderBlockDoubles = 40;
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

// Tracked points (WaveKinematics::sample_tracked): a point's spatial phasors
// P_c = a_c e^{i (kx_c x + ky_c y + phase_c)} on the cells of FirstOrderCells (pr, pi: one
// per cell), carried from call to call while the point moves a little.
// first_order_phasors: P at (x, y), from the sincos of first_order_sums.
void first_order_phasors(const FirstOrderCells& cells, double x, double y, double* pr, double* pi);
// tracked_first_order_sums: when `rotate`, first P_c *= e^{i eps_c}, eps_c = kx_c dx + ky_c dy,
// with e^{i eps} from the Taylor polynomials of cos to degree 8 and sin to degree 9 without
// reduction: the caller keeps |eps_c| <= kTrackMaxAngle for every cell, where the first
// omitted terms are below 2.8e-17 (0.1^10 / 10!) and 2.6e-19 (0.1^11 / 11!). Then the sums of
// first_order_sums at a time t from the frequencies' time factors w_f = e^{-i omega_f t} =
// wr_f + i wi_f (n_freq each): with S_f = sum_d P, X_f = sum_d kx P and Y_f = sum_d ky P,
// sums = (Re w S, Im w S, Re w X, Re w Y, Im w X, Im w Y) laid out as first_order_sums writes
// them (a e^{i (k.x + phase - omega t)} = P w).
inline constexpr double kTrackMaxAngle = 0.1;
void tracked_first_order_sums(const FirstOrderCells& cells, bool rotate, double dx, double dy,
                              const double* wr, const double* wi, double* pr, double* pi,
                              double* sums);

// Points along a line (a Morison member's equally spaced strips): the phasors of a point from
// those of the point before it, P_c = P_prev,c R_c (1 + i eps_c), with the cell rotations
// R_c = e^{i (kx_c sx + ky_c sy)} of the spacing (sx, sy) (cell_rotations) and the first-order
// correction eps_c = kx_c ex + ky_c ey for a spacing that differs from (sx, sy) by (ex, ey): the
// caller keeps max |eps_c| <= kChainMaxResidual, where the omitted eps^2 / 2 is below 5e-17.
// P is written to pr, pi (n_cells each), then the sums of tracked_first_order_sums from it.
inline constexpr double kChainMaxResidual = 1e-8;
void cell_rotations(const FirstOrderCells& cells, double sx, double sy, double* rr, double* ri);
void chained_first_order_sums(const FirstOrderCells& cells, const double* rr, const double* ri,
                              double ex, double ey, const double* prev_r, const double* prev_i,
                              const double* wr, const double* wi, double* pr, double* pi,
                              double* sums);

// e^x for n arguments with |x| <= 700, as first_order_profiles computes it (exp_avx2: a
// reduction by ln 2 and a Taylor polynomial of degree 13, no division; within 2 units in the
// last place of libm in sincos_test).
void exp_avx2(const double* x, double* y, std::size_t n);

// The first-order kinematics from those sums and the depth profiles of each frequency at the
// (stretched) depth ze <= 0: with up = e^{k ze} and down = e^{-k (ze + 2 h)} by exp_avx2's
// polynomial while both exponents are at least -700 (else up by xsimd::exp, within one unit in
// the last place of libm, and down = e^{-2kh} / up, taken directly where up underflows),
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

// The per-point second-order pair sums of WaveField (grid_pair_sums) for one frequency fa and
// its pairs with the n higher frequencies fb = fa + 1 + j, j < n, four j a batch. The cells
// (d * row + f, row >= fa + 1 + n + 3, zero beyond the last frequency) hold the point's
// first-order amplitudes Z = zr + i zi and the wave vectors kx, ky. The ordered direction
// pairs (da, db) of each |direction difference| q < nq are pair_da/pair_db[pair_first[q] ..
// pair_first[q + 1]). Per (q, j) the kernel forms, summed in registers over those pairs,
//   S0 = sum Z_a Z_b, SX = sum (kx_a + kx_b) Z_a Z_b, SY (sum term)
//   D0 = sum Z_b conj(Z_a), DX = sum (kx_b - kx_a) Z_b conj(Z_a), DY (difference term)
// (a = (da, fa), b = (db, fb)), applies the kernel coefficients of the entry (fa, fb, q) and
// sums over q. coef holds, per q, kPairCoefs rows of lp doubles (lp >= n, a multiple of 4,
// zero padding): for the sum term eta (re, im), potential (re, im), |K|, e^{-2|K|h} and
// 1 / (1 + e^{-2|K|h}), then the same seven for the difference term. out holds
// kPairOutputs rows of lp: the sum term's eta, phi, u, v, w (re, im each), then the
// difference term's: eta += eta_K S0, and with kinematics (cf = potential fc, fc and fs the
// depth factors cosh(|K| (z + h)) / cosh(|K| h) and |K| sinh(|K| (z + h)) / cosh(|K| h) at
// z <= 0): phi += cf S0, u += i cf SX, v += i cf SY, w += potential fs S0. Without kinematics
// only the eta rows are written (the others are left alone).
inline constexpr std::size_t kPairCoefs = 14;
inline constexpr std::size_t kPairOutputs = 20;
struct PairSumRow {
  const double *zr, *zi, *kx, *ky;
  std::size_t row = 0;
  const int *pair_da, *pair_db, *pair_first;
  std::size_t nq = 0;
  const double* coef;
  std::size_t lp = 0;
  std::size_t fa = 0, n = 0;
  double z = 0.0, depth = 0.0;
  bool kinematics = false;
};
void pair_sums_row(const PairSumRow& in, double* out);

// WaveField keeps its pair_sums_row coefficients as one table when it takes at most 64 MB and
// otherwise writes each frequency's rows as a point needs them. For tests: while a
// NoPairCoefTableScope lives, fields built on this thread keep no table (the second way).
bool pair_coef_table_allowed();
class NoPairCoefTableScope {
 public:
  NoPairCoefTableScope();
  ~NoPairCoefTableScope();
  NoPairCoefTableScope(const NoPairCoefTableScope&) = delete;
  NoPairCoefTableScope& operator=(const NoPairCoefTableScope&) = delete;

 private:
  bool previous_;
};

// The spurious free waves (spurious_free_waves, lattice merge) of the pairs (n, m) of one
// component m (hi) with the n_lo components n of one lower frequency (lo, from its first):
// per pair its sum wave (bin b_m + b_n) and difference wave (bin b_m - b_n), with the
// operations of the scalar loop in their order (-ffp-contract=off: the same amplitudes, wave
// numbers and stencils bit for bit; theta from libm's atan2). Per component (FreeWaveComponents,
// sorted order): the flap stroke per amplitude sigma, the velocity factors alpha, beta, gamma,
// kx, ky and the complex amplitude. Per pair (n_lo each, in `entry`): the table entry's bound
// potential (re, im) and cosh-cosh integral of the sum term, then the same three of the
// difference term. Per term (FreeWaveTerm): the bin's free wave number K and mode factor, the
// paddle integrals J1, J2 of the lower and of the higher frequency at that bin, and the bin's
// lattice: nodes -half..half (re, im interleaved) at `spacing`. A wave that propagates
// (K > |K_y|) and whose stencil of kFreeWaveStencil nodes fits the lattice is spread onto it
// here, in the order of n, with lagrange_w the barycentric weights; out.sum.kind[n] and
// out.diff.kind[n] tell the caller 0: does not propagate, 1: spread, 2: outside the lattice
// (to keep exact), with its a (re, im), K_y and |a| in the arrays of the same index.
inline constexpr int kFreeWaveStencil = 10;
struct FreeWaveComponents {
  const double *sigma_r, *sigma_i, *alpha_r, *alpha_i, *beta, *gamma_r, *gamma_i, *kx, *ky, *amp_r,
      *amp_i;
};
struct FreeWaveTerm {
  double big_k = 0.0, mode_factor = 0.0;
  double j1_lo = 0.0, j2_lo = 0.0, j1_hi = 0.0, j2_hi = 0.0;
  double spacing = 0.0;
  int half = 0;
  double* nodes = nullptr;
};
struct FreeWavePairs {
  FreeWaveComponents lo, hi;  // lo at its first component, hi at m
  inline static constexpr std::size_t kEntryValues = 6;
  const double* entry[kEntryValues] = {};  // per n
  std::size_t n_lo = 0;
  FreeWaveTerm sum, diff;
  double x_c = 0.0, y_c = 0.0;
  const double* lagrange_w = nullptr;
};
struct FreeWaveOut {
  signed char* kind;
  double *a_r, *a_i, *k_y, *abs_a;  // n_lo rounded up to four each
};
struct FreeWaveLists {
  FreeWaveOut sum, diff;
};
void free_wave_pairs(const FreeWavePairs& in, const FreeWaveLists& out);

// Rotating phasors: for i < n_steps, out[i] = sum_q Re c_q (summed in lanes), then
// c_q *= r_q (fused). cr, ci (updated in place), rr and ri have n entries, n a multiple of 4
// (pad with c = 0).
void rotate_and_sum(double* cr, double* ci, const double* rr, const double* ri, std::size_t n,
                    std::size_t n_steps, double* out);

}  // namespace basintwin::waves::detail
