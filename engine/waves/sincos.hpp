// Sine and cosine of many arguments at once: the first-order kinematics evaluate one phase per
// wave component per point and time step (2415 components in the spread F14s), and scalar
// libm sincos was 44 % of a coupled F14s run (perf, 2026-12-13).
#pragma once

#include <span>

namespace basintwin::waves::detail {

// |x| up to which the vector path reduces arguments itself; beyond it std::sin and std::cos
// (NaN and infinity give NaN on either path).
inline constexpr double kSincosVectorLimit = 1e9;

// s[i] = sin(x[i]) and c[i] = cos(x[i]) for i < x.size(); s and c must have x.size()
// elements (not checked beyond an assert). On CPUs with AVX2 and FMA: four arguments at a
// time (xsimd batches, simd_kernels_avx2.cpp), reduced by pi/2 in three parts (Cody-Waite with FMA;
// exact enough for |x| <= 1e9) and Taylor polynomials to degree 17 (sin) and 18 (cos) on [-pi/4,
// pi/4], whose truncation error is below 1e-19; the result is within a few units in the last place
// of the libm value (sincos_test.cpp). Elsewhere std::sin and std::cos. The result of an element
// does not depend on its position in the array.
void sincos_array(std::span<const double> x, std::span<double> s, std::span<double> c);

}  // namespace basintwin::waves::detail
