#include "engine/waves/simd_kernels.hpp"

#include <cstdlib>

namespace basintwin::waves::detail {
namespace {
thread_local bool scalar_only = false;
thread_local bool no_coef_table = false;
}  // namespace

NoPairCoefTableScope::NoPairCoefTableScope() : previous_(no_coef_table) { no_coef_table = true; }
NoPairCoefTableScope::~NoPairCoefTableScope() { no_coef_table = previous_; }
bool pair_coef_table_allowed() { return !no_coef_table; }

ScalarKernelsScope::ScalarKernelsScope() : previous_(scalar_only) { scalar_only = true; }
ScalarKernelsScope::~ScalarKernelsScope() { scalar_only = previous_; }
bool simd_kernels_available() { return cpu_has_simd_kernels() && !scalar_only; }

#if defined(BASINTWIN_WAVES_AVX2_KERNELS)
bool cpu_has_simd_kernels() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}
#else
// Built without the AVX2 file (not x86-64, or another compiler): the scalar paths only.
bool cpu_has_simd_kernels() { return false; }
void sincos_avx2(const double*, double*, double*, std::size_t) { std::abort(); }
void exp_avx2(const double*, double*, std::size_t) { std::abort(); }
void second_order_sums(const double*, std::size_t, const double*, const double*, double, double*) {
  std::abort();
}
void first_order_sums(const FirstOrderCells&, double, double, double, double*) { std::abort(); }
void pair_sums_row(const PairSumRow&, double*) { std::abort(); }
void first_order_phasors(const FirstOrderCells&, double, double, double*, double*) { std::abort(); }
void tracked_first_order_sums(const FirstOrderCells&, bool, double, double, const double*,
                              const double*, double*, double*, double*) {
  std::abort();
}
void first_order_profiles(const FrequencyProfiles&, const double*, double, double, double, double,
                          double*) {
  std::abort();
}
void rotate_and_sum(double*, double*, const double*, const double*, std::size_t, std::size_t,
                    double*) {
  std::abort();
}
void free_wave_pairs(const FreeWavePairs&, const FreeWaveLists&) { std::abort(); }
void cell_rotations(const FirstOrderCells&, double, double, double*, double*) { std::abort(); }
void chained_first_order_sums(const FirstOrderCells&, const double*, const double*, double, double,
                              const double*, const double*, const double*, const double*, double*,
                              double*, double*) {
  std::abort();
}
#endif

}  // namespace basintwin::waves::detail
