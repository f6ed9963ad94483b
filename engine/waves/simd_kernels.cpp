#include "engine/waves/simd_kernels.hpp"

#include <cstdlib>

namespace basintwin::waves::detail {

#if defined(BASINTWIN_WAVES_AVX2_KERNELS)
bool simd_kernels_available() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}
#else
// Built without the AVX2 file (not x86-64, or another compiler): the scalar paths only.
bool simd_kernels_available() { return false; }
void sincos_avx2(const double*, double*, double*, std::size_t) { std::abort(); }
void second_order_sums(const double*, std::size_t, const double*, const double*, double, double*) {
  std::abort();
}
void first_order_sums(const FirstOrderCells&, double, double, double, double*) { std::abort(); }
#endif

}  // namespace basintwin::waves::detail
