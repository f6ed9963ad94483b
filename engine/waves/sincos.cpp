#include "engine/waves/sincos.hpp"

#include <cassert>
#include <cmath>
#include <cstddef>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace basintwin::waves::detail {

namespace {

void sincos_scalar(const double* x, double* s, double* c, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    s[i] = std::sin(x[i]);
    c[i] = std::cos(x[i]);
  }
}

#if defined(__x86_64__)

constexpr double factorial(int n) {
  double f = 1.0;  // exact up to 22! in binary64
  for (int i = 2; i <= n; ++i) f *= i;
  return f;
}

// pi/2 = kPio2a + kPio2b + kPio2c to about 160 bits (the first two are the double nearest to
// pi/2 and the double nearest to the remainder; the third the remainder after that).
constexpr double kPio2a = 0x1.921fb54442d18p+0;
constexpr double kPio2b = 0x1.1a62633145c07p-54;
constexpr double kPio2c = -0x1.f1976b7ed8fbcp-110;
constexpr double kTwoOverPi = 0.6366197723675814;

// Taylor coefficients: sin r = r + r^3 (S1 + r^2 (S2 + ... S8)), S_k = (-1)^k / (2k + 1)!;
// cos r = 1 + r^2 (C1 + r^2 (C2 + ... C9)), C_k = (-1)^k / (2k)!. On |r| <= pi/4 the first
// omitted terms are (pi/4)^19 / 19! = 8e-20 and (pi/4)^20 / 20! = 3e-21.
__attribute__((target("avx2,fma"))) __m256d sin_poly(__m256d r, __m256d z) {
  __m256d p = _mm256_set1_pd(1.0 / factorial(17));
  p = _mm256_fmadd_pd(p, z, _mm256_set1_pd(-1.0 / factorial(15)));
  p = _mm256_fmadd_pd(p, z, _mm256_set1_pd(1.0 / factorial(13)));
  p = _mm256_fmadd_pd(p, z, _mm256_set1_pd(-1.0 / factorial(11)));
  p = _mm256_fmadd_pd(p, z, _mm256_set1_pd(1.0 / factorial(9)));
  p = _mm256_fmadd_pd(p, z, _mm256_set1_pd(-1.0 / factorial(7)));
  p = _mm256_fmadd_pd(p, z, _mm256_set1_pd(1.0 / factorial(5)));
  p = _mm256_fmadd_pd(p, z, _mm256_set1_pd(-1.0 / factorial(3)));
  return _mm256_fmadd_pd(_mm256_mul_pd(r, z), p, r);
}

__attribute__((target("avx2,fma"))) __m256d cos_poly(__m256d z) {
  __m256d p = _mm256_set1_pd(-1.0 / factorial(18));
  p = _mm256_fmadd_pd(p, z, _mm256_set1_pd(1.0 / factorial(16)));
  p = _mm256_fmadd_pd(p, z, _mm256_set1_pd(-1.0 / factorial(14)));
  p = _mm256_fmadd_pd(p, z, _mm256_set1_pd(1.0 / factorial(12)));
  p = _mm256_fmadd_pd(p, z, _mm256_set1_pd(-1.0 / factorial(10)));
  p = _mm256_fmadd_pd(p, z, _mm256_set1_pd(1.0 / factorial(8)));
  p = _mm256_fmadd_pd(p, z, _mm256_set1_pd(-1.0 / factorial(6)));
  p = _mm256_fmadd_pd(p, z, _mm256_set1_pd(1.0 / factorial(4)));
  p = _mm256_fmadd_pd(p, z, _mm256_set1_pd(-1.0 / factorial(2)));
  return _mm256_fmadd_pd(z, p, _mm256_set1_pd(1.0));
}

// Four arguments, all with |x| <= kSincosVectorLimit (or NaN/inf: NaN out).
__attribute__((target("avx2,fma"))) void sincos4(const double* x, double* s, double* c) {
  const __m256d vx = _mm256_loadu_pd(x);
  // x = q pi/2 + r, |r| <= pi/4 (up to the rounding of q near odd multiples of pi/4).
  const __m256d q = _mm256_round_pd(_mm256_mul_pd(vx, _mm256_set1_pd(kTwoOverPi)),
                                    _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m256d r = _mm256_fnmadd_pd(q, _mm256_set1_pd(kPio2a), vx);
  r = _mm256_fnmadd_pd(q, _mm256_set1_pd(kPio2b), r);
  r = _mm256_fnmadd_pd(q, _mm256_set1_pd(kPio2c), r);
  const __m256d z = _mm256_mul_pd(r, r);
  const __m256d sr = sin_poly(r, z);
  const __m256d cr = cos_poly(z);
  // Quadrant j = q mod 4: sin x = (s, c, -s, -c)[j], cos x = (c, -s, -c, s)[j].
  const __m256i j = _mm256_cvtepi32_epi64(_mm256_cvtpd_epi32(q));
  const __m256i one = _mm256_set1_epi64x(1), two = _mm256_set1_epi64x(2);
  const __m256d swap = _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(j, one), one));
  const __m256d sin_negative =
      _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(j, two), two));
  const __m256d cos_negative = _mm256_castsi256_pd(
      _mm256_cmpeq_epi64(_mm256_and_si256(_mm256_add_epi64(j, one), two), two));
  const __m256d sign = _mm256_set1_pd(-0.0);
  const __m256d vs = _mm256_xor_pd(_mm256_blendv_pd(sr, cr, swap), _mm256_and_pd(sin_negative, sign));
  const __m256d vc = _mm256_xor_pd(_mm256_blendv_pd(cr, sr, swap), _mm256_and_pd(cos_negative, sign));
  _mm256_storeu_pd(s, vs);
  _mm256_storeu_pd(c, vc);
}

// Four arguments through the vector kernel; lanes beyond kSincosVectorLimit are then redone
// with libm, so each element's result depends on that element only.
void sincos4_checked(const double* x, double* s, double* c) {
  sincos4(x, s, c);
  for (int k = 0; k < 4; ++k) {
    if (std::abs(x[k]) > kSincosVectorLimit) sincos_scalar(x + k, s + k, c + k, 1);
  }
}

void sincos_avx2(const double* x, double* s, double* c, std::size_t n) {
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) sincos4_checked(x + i, s + i, c + i);
  if (i == n) return;
  // The tail through the same kernel, padded.
  double xt[4] = {0.0, 0.0, 0.0, 0.0}, st[4], ct[4];
  for (std::size_t k = i; k < n; ++k) xt[k - i] = x[k];
  sincos4_checked(xt, st, ct);
  for (std::size_t k = i; k < n; ++k) {
    s[k] = st[k - i];
    c[k] = ct[k - i];
  }
}

bool has_avx2_fma() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}

#endif

}  // namespace

void sincos_array(std::span<const double> x, std::span<double> s, std::span<double> c) {
  assert(s.size() == x.size() && c.size() == x.size());
#if defined(__x86_64__)
  if (has_avx2_fma()) {
    sincos_avx2(x.data(), s.data(), c.data(), x.size());
    return;
  }
#endif
  sincos_scalar(x.data(), s.data(), c.data(), x.size());
}

}  // namespace basintwin::waves::detail
