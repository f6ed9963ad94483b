#include "engine/waves/sincos.hpp"

#include <cassert>
#include <cmath>
#include <cstddef>

#include "engine/waves/simd_kernels.hpp"

namespace basintwin::waves::detail {

namespace {

void sincos_scalar(const double* x, double* s, double* c, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    s[i] = std::sin(x[i]);
    c[i] = std::cos(x[i]);
  }
}

}  // namespace

void sincos_array(std::span<const double> x, std::span<double> s, std::span<double> c) {
  assert(s.size() == x.size() && c.size() == x.size());
  if (cpu_has_simd_kernels()) {
    sincos_avx2(x.data(), s.data(), c.data(), x.size());
    return;
  }
  sincos_scalar(x.data(), s.data(), c.data(), x.size());
}

}  // namespace basintwin::waves::detail
