// The kernels of simd_kernels.hpp for AVX2 + FMA (xsimd::fma3<xsimd::avx2>, four doubles a
// batch). This file is compiled with -mavx2 -mfma -ffp-contract=off and holds nothing else:
// every function here is only reached through simd_kernels_available(), and no inline
// function shared with the rest of the program is used in it (so that no AVX2 copy of one can
// be picked by the linker for code that runs on other CPUs).
#include <xsimd/xsimd.hpp>

#include <immintrin.h>

#include <cstdint>

#include "engine/waves/simd_kernels.hpp"
#include "engine/waves/sincos.hpp"

namespace basintwin::waves::detail {
namespace {

using Arch = xsimd::fma3<xsimd::avx2>;
using Batch = xsimd::batch<double, Arch>;
constexpr std::size_t kLanes = Batch::size;
static_assert(kLanes == 4);

// The first-order sums of four frequencies of a tracked point: its phasors p summed over the
// directions (s), weighted by k_x (x) and by k_y (y); store() writes them times the
// frequencies' time factor w = e^{-i omega t} as the six rows (nf apart) Re(s w), Im(s w),
// Re(x w), Re(y w), Im(x w), Im(y w).
struct TrackedSums {
  Batch sr = Batch(0.0), si = Batch(0.0), xr = Batch(0.0), xi = Batch(0.0), yr = Batch(0.0),
        yi = Batch(0.0);

  void add(Batch kx, Batch ky, Batch p_r, Batch p_i) {
    sr = sr + p_r;
    si = si + p_i;
    xr = xsimd::fma(kx, p_r, xr);
    xi = xsimd::fma(kx, p_i, xi);
    yr = xsimd::fma(ky, p_r, yr);
    yi = xsimd::fma(ky, p_i, yi);
  }

  void store(double* sums, std::size_t nf, std::size_t f, const double* wr,
             const double* wi) const {
    const Batch w_r = Batch::load_unaligned(wr + f), w_i = Batch::load_unaligned(wi + f);
    xsimd::fms(sr, w_r, si * w_i).store_unaligned(sums + f);
    xsimd::fma(sr, w_i, si * w_r).store_unaligned(sums + nf + f);
    xsimd::fms(xr, w_r, xi * w_i).store_unaligned(sums + 2 * nf + f);
    xsimd::fms(yr, w_r, yi * w_i).store_unaligned(sums + 3 * nf + f);
    xsimd::fma(xr, w_i, xi * w_r).store_unaligned(sums + 4 * nf + f);
    xsimd::fma(yr, w_i, yi * w_r).store_unaligned(sums + 5 * nf + f);
  }
};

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
inline Batch sin_poly(Batch r, Batch z) {
  Batch p(1.0 / factorial(17));
  p = xsimd::fma(p, z, Batch(-1.0 / factorial(15)));
  p = xsimd::fma(p, z, Batch(1.0 / factorial(13)));
  p = xsimd::fma(p, z, Batch(-1.0 / factorial(11)));
  p = xsimd::fma(p, z, Batch(1.0 / factorial(9)));
  p = xsimd::fma(p, z, Batch(-1.0 / factorial(7)));
  p = xsimd::fma(p, z, Batch(1.0 / factorial(5)));
  p = xsimd::fma(p, z, Batch(-1.0 / factorial(3)));
  return xsimd::fma(r * z, p, r);
}

inline Batch cos_poly(Batch z) {
  Batch p(-1.0 / factorial(18));
  p = xsimd::fma(p, z, Batch(1.0 / factorial(16)));
  p = xsimd::fma(p, z, Batch(-1.0 / factorial(14)));
  p = xsimd::fma(p, z, Batch(1.0 / factorial(12)));
  p = xsimd::fma(p, z, Batch(-1.0 / factorial(10)));
  p = xsimd::fma(p, z, Batch(1.0 / factorial(8)));
  p = xsimd::fma(p, z, Batch(-1.0 / factorial(6)));
  p = xsimd::fma(p, z, Batch(1.0 / factorial(4)));
  p = xsimd::fma(p, z, Batch(-1.0 / factorial(2)));
  return xsimd::fma(z, p, Batch(1.0));
}

// e^x for -700 <= x <= 700 without a division: x = n ln 2 + r (n the nearest integer, the
// product n ln 2 in two parts), |r| <= ln 2 / 2, e^r by its Taylor polynomial to degree 13
// (first omitted term (ln 2 / 2)^14 / 14! = 4e-18), times 2^n assembled in the exponent bits.
constexpr double kInvLn2 = 1.4426950408889634;
constexpr double kLn2Hi = 0x1.62e42fefa3800p-1;  // the high part has 12 trailing zero bits
constexpr double kLn2Lo = 0x1.ef35793c7673p-45;
constexpr double kExpPolyLimit = 700.0;
inline Batch exp_poly(Batch x) {
  using IBatch = xsimd::batch<std::int64_t, Arch>;
  const Batch shifter(0x1.8p52);  // adding it rounds to an integer in the low mantissa bits
  const Batch t = xsimd::fma(x, Batch(kInvLn2), shifter);
  const Batch n = t - shifter;
  Batch r = xsimd::fnma(n, Batch(kLn2Hi), x);
  r = xsimd::fnma(n, Batch(kLn2Lo), r);
  Batch p(1.0 / factorial(13));
  for (int i = 12; i >= 1; --i) p = xsimd::fma(p, r, Batch(1.0 / factorial(i)));
  p = xsimd::fma(p, r, Batch(1.0));
  const IBatch e =
      (xsimd::bitwise_cast<IBatch>(t) - xsimd::bitwise_cast<IBatch>(shifter) + IBatch(1023)) << 52;
  return p * xsimd::bitwise_cast<Batch>(e);
}

// Four arguments with |x| <= kSincosVectorLimit (NaN and infinity give NaN).
inline void sincos4(Batch x, Batch& s, Batch& c) {
  // x = q pi/2 + r, |r| <= pi/4 (up to the rounding of q near odd multiples of pi/4).
  const Batch q = xsimd::nearbyint(x * Batch(kTwoOverPi));
  Batch r = xsimd::fnma(q, Batch(kPio2a), x);
  r = xsimd::fnma(q, Batch(kPio2b), r);
  r = xsimd::fnma(q, Batch(kPio2c), r);
  const Batch z = r * r;
  const Batch sr = sin_poly(r, z);
  const Batch cr = cos_poly(z);
  // Quadrant j = q mod 4 (exact: q is an integer below 2^31): sin x = (s, c, -s, -c)[j],
  // cos x = (c, -s, -c, s)[j].
  const Batch j = q - Batch(4.0) * xsimd::floor(q * Batch(0.25));
  const auto one = j == Batch(1.0), two = j == Batch(2.0), three = j == Batch(3.0);
  const auto swap = one || three;
  const Batch vs = xsimd::select(swap, cr, sr), vc = xsimd::select(swap, sr, cr);
  s = xsimd::select(two || three, -vs, vs);
  c = xsimd::select(one || two, -vc, vc);
}

// The sincos of the first-order kernel, for arguments known to be within
// kSincosVectorLimit: the reduction by pi/2 in two parts (the third part of sincos4 changes r
// by less than q 2e-33, below 1e-23 for |q| < 1e9) and the Taylor polynomials one degree
// shorter (15 and 16: their first omitted terms on |r| <= pi/4 are 4.5e-17 and 3.1e-18, below
// half a unit in the last place of results of magnitude 0.7 and more, where they matter).
inline void sincos4_short(Batch x, Batch& s, Batch& c) {
  const Batch q = xsimd::nearbyint(x * Batch(kTwoOverPi));
  Batch r = xsimd::fnma(q, Batch(kPio2a), x);
  r = xsimd::fnma(q, Batch(kPio2b), r);
  const Batch z = r * r;
  Batch ps(-1.0 / factorial(15));
  ps = xsimd::fma(ps, z, Batch(1.0 / factorial(13)));
  ps = xsimd::fma(ps, z, Batch(-1.0 / factorial(11)));
  ps = xsimd::fma(ps, z, Batch(1.0 / factorial(9)));
  ps = xsimd::fma(ps, z, Batch(-1.0 / factorial(7)));
  ps = xsimd::fma(ps, z, Batch(1.0 / factorial(5)));
  ps = xsimd::fma(ps, z, Batch(-1.0 / factorial(3)));
  const Batch sr = xsimd::fma(r * z, ps, r);
  Batch pc(1.0 / factorial(16));
  pc = xsimd::fma(pc, z, Batch(-1.0 / factorial(14)));
  pc = xsimd::fma(pc, z, Batch(1.0 / factorial(12)));
  pc = xsimd::fma(pc, z, Batch(-1.0 / factorial(10)));
  pc = xsimd::fma(pc, z, Batch(1.0 / factorial(8)));
  pc = xsimd::fma(pc, z, Batch(-1.0 / factorial(6)));
  pc = xsimd::fma(pc, z, Batch(1.0 / factorial(4)));
  pc = xsimd::fma(pc, z, Batch(-1.0 / factorial(2)));
  const Batch cr = xsimd::fma(z, pc, Batch(1.0));
  const Batch j = q - Batch(4.0) * xsimd::floor(q * Batch(0.25));
  const auto one = j == Batch(1.0), two = j == Batch(2.0), three = j == Batch(3.0);
  const auto swap = one || three;
  const Batch vs = xsimd::select(swap, cr, sr), vc = xsimd::select(swap, sr, cr);
  s = xsimd::select(two || three, -vs, vs);
  c = xsimd::select(one || two, -vc, vc);
}

// sincos4 with the lanes beyond kSincosVectorLimit redone by libm (each element's result
// depends on that element only).
inline void sincos4_checked(Batch x, Batch& s, Batch& c) {
  sincos4(x, s, c);
  if (xsimd::any(xsimd::abs(x) > Batch(kSincosVectorLimit))) {
    alignas(32) double xa[kLanes], sa[kLanes], ca[kLanes];
    x.store_aligned(xa);
    s.store_aligned(sa);
    c.store_aligned(ca);
    for (std::size_t k = 0; k < kLanes; ++k) {
      if (__builtin_fabs(xa[k]) > kSincosVectorLimit) {
        sa[k] = __builtin_sin(xa[k]);
        ca[k] = __builtin_cos(xa[k]);
      }
    }
    s = Batch::load_aligned(sa);
    c = Batch::load_aligned(ca);
  }
}

}  // namespace

void sincos_avx2(const double* x, double* s, double* c, std::size_t n) {
  std::size_t i = 0;
  Batch vs, vc;
  for (; i + kLanes <= n; i += kLanes) {
    sincos4_checked(Batch::load_unaligned(x + i), vs, vc);
    vs.store_unaligned(s + i);
    vc.store_unaligned(c + i);
  }
  if (i == n) return;
  // The tail through the same kernel, padded.
  alignas(32) double xt[kLanes] = {0.0, 0.0, 0.0, 0.0}, st[kLanes], ct[kLanes];
  for (std::size_t k = i; k < n; ++k) xt[k - i] = x[k];
  sincos4_checked(Batch::load_aligned(xt), vs, vc);
  vs.store_aligned(st);
  vc.store_aligned(ct);
  for (std::size_t k = i; k < n; ++k) {
    s[k] = st[k - i];
    c[k] = ct[k - i];
  }
}

void second_order_sums(const double* coef, std::size_t n_bins, const double* wr, const double* wi,
                       double two_pi_df, double* out) {
  // Two bins per step into separate accumulators (the sums are latency-bound otherwise); phi
  // four bins at once from the block's phi lanes.
  Batch value0(0.0), value1(0.0), rate0(0.0), rate1(0.0), phi(0.0);
  auto bin = [&](const double* cj, std::size_t j, Batch& value, Batch& rate) {
    const Batch br = Batch::load_unaligned(cj), bi = Batch::load_unaligned(cj + 4);
    const Batch vr(wr[j]), vi(wi[j]);
    const double omega = two_pi_df * static_cast<double>(j);
    value = xsimd::fma(br, vr, xsimd::fnma(bi, vi, value));
    rate = xsimd::fma(Batch(omega), xsimd::fma(br, vi, bi * vr), rate);
  };
  alignas(32) static constexpr double kOffsets[kLanes] = {0.0, 1.0, 2.0, 3.0};
  const Batch lane_offset = Batch::load_aligned(kOffsets);
  const std::size_t blocks = (n_bins + kSecondOrderBlock - 1) / kSecondOrderBlock;
  for (std::size_t k = 0; k < blocks; ++k) {
    const double* cb = coef + kSecondOrderBlockDoubles * k;
    const std::size_t j = kSecondOrderBlock * k;
    bin(cb, j, value0, rate0);
    bin(cb + 8, j + 1, value1, rate1);
    bin(cb + 16, j + 2, value0, rate0);
    bin(cb + 24, j + 3, value1, rate1);
    const Batch omega = Batch(two_pi_df) * (Batch(static_cast<double>(j)) + lane_offset);
    const Batch pr = Batch::load_unaligned(cb + 32), pi = Batch::load_unaligned(cb + 36);
    const Batch vr = Batch::load_unaligned(wr + j), vi = Batch::load_unaligned(wi + j);
    phi = xsimd::fma(omega, xsimd::fma(pr, vi, pi * vr), phi);
  }
  alignas(32) double r[kLanes];
  (value0 + value1).store_unaligned(out);
  (rate0 + rate1).store_aligned(r);
  out[4] = r[0];
  out[5] = r[1];
  out[6] = r[2];
  out[7] = xsimd::hadd(phi);
}

void first_order_sums(const FirstOrderCells& cells, double x, double y, double t, double* sums) {
  const std::size_t nf = cells.n_freq;
  const Batch vx(x), vy(y), vt(t);
  // Every phase is within the bound of the short sincos when this is (NaN: the checked one).
  const double bound = cells.max_abs_kx * __builtin_fabs(x) + cells.max_abs_ky * __builtin_fabs(y) +
                       cells.max_abs_phase + cells.max_omega * __builtin_fabs(t);
  const bool short_sincos = bound <= 0.5 * kSincosVectorLimit;
  for (std::size_t f = 0; f < nf; f += kLanes) {
    Batch c(0.0), s(0.0), xc(0.0), yc(0.0), xs(0.0), ys(0.0);
    for (std::size_t d = 0; d < cells.n_directions; ++d) {
      const std::size_t i = d * nf + f;
      const Batch phase =
          xsimd::fma(Batch::load_unaligned(cells.kx + i), vx,
                     xsimd::fma(Batch::load_unaligned(cells.ky + i), vy,
                                xsimd::fnma(Batch::load_unaligned(cells.omega + i), vt,
                                            Batch::load_unaligned(cells.phase + i))));
      Batch sn, cs;
      if (short_sincos) {
        sincos4_short(phase, sn, cs);
      } else {
        sincos4_checked(phase, sn, cs);
      }
      const Batch a = Batch::load_unaligned(cells.amplitude + i);
      const Batch akx = Batch::load_unaligned(cells.a_kx + i);
      const Batch aky = Batch::load_unaligned(cells.a_ky + i);
      c = xsimd::fma(a, cs, c);
      s = xsimd::fma(a, sn, s);
      xc = xsimd::fma(akx, cs, xc);
      yc = xsimd::fma(aky, cs, yc);
      xs = xsimd::fma(akx, sn, xs);
      ys = xsimd::fma(aky, sn, ys);
    }
    c.store_unaligned(sums + f);
    s.store_unaligned(sums + nf + f);
    xc.store_unaligned(sums + 2 * nf + f);
    yc.store_unaligned(sums + 3 * nf + f);
    xs.store_unaligned(sums + 4 * nf + f);
    ys.store_unaligned(sums + 5 * nf + f);
  }
}

namespace {

// The entries' coefficients of one term (kSum: the sum term) applied to its sums into out.
template <bool kSum, bool kKinematics>
inline void apply_pair_term(const PairSumRow& in, std::size_t q, std::size_t j, Batch s0r,
                            Batch s0i, Batch sxr, Batch sxi, Batch syr, Batch syi, double* out) {
  const std::size_t lp = in.lp;
  const double* c = in.coef + (q * kPairCoefs + (kSum ? 0 : 7)) * lp + j;
  double* o = out + (kSum ? 0 : 10) * lp + j;
  auto add = [&](std::size_t row, Batch v) {
    (Batch::load_unaligned(o + row * lp) + v).store_unaligned(o + row * lp);
  };
  const Batch er = Batch::load_unaligned(c), ei = Batch::load_unaligned(c + lp);
  add(0, xsimd::fms(er, s0r, ei * s0i));
  add(1, xsimd::fma(er, s0i, ei * s0r));
  if constexpr (kKinematics) {
    const Batch pr = Batch::load_unaligned(c + 2 * lp), pim = Batch::load_unaligned(c + 3 * lp);
    const Batch k = Batch::load_unaligned(c + 4 * lp);
    const Batch e2 = Batch::load_unaligned(c + 5 * lp), inv = Batch::load_unaligned(c + 6 * lp);
    const Batch up = xsimd::exp(k * Batch(in.z));
    Batch down = e2 / up;
    if (xsimd::any(up < Batch(1e-290))) down = xsimd::exp(-(k * Batch(in.z + 2.0 * in.depth)));
    const Batch fc = (up + down) * inv, fs = k * (up - down) * inv;
    const Batch cfr = pr * fc, cfi = pim * fc;
    add(2, xsimd::fms(cfr, s0r, cfi * s0i));  // phi += cf S0
    add(3, xsimd::fma(cfr, s0i, cfi * s0r));
    // u += i cf SX: Re = -Im(cf SX), Im = Re(cf SX)
    add(4, -xsimd::fma(cfr, sxi, cfi * sxr));
    add(5, xsimd::fms(cfr, sxr, cfi * sxi));
    add(6, -xsimd::fma(cfr, syi, cfi * syr));
    add(7, xsimd::fms(cfr, syr, cfi * syi));
    const Batch wr = pr * fs, wi = pim * fs;  // w += potential fs S0
    add(8, xsimd::fms(wr, s0r, wi * s0i));
    add(9, xsimd::fma(wr, s0i, wi * s0r));
  }
}

// The pairs of q for the batch at j: both terms' sums in one pass over the pairs (the loads
// shared), then their entries applied into out.
template <bool kKinematics>
inline void pair_terms(const PairSumRow& in, std::size_t q, std::size_t j, double* out) {
  const std::size_t fb = in.fa + 1 + j;
  Batch s0r(0.0), s0i(0.0), sxr(0.0), sxi(0.0), syr(0.0), syi(0.0);
  Batch d0r(0.0), d0i(0.0), dxr(0.0), dxi(0.0), dyr(0.0), dyi(0.0);
  for (int p = in.pair_first[q]; p < in.pair_first[q + 1]; ++p) {
    const std::size_t ia = static_cast<std::size_t>(in.pair_da[p]) * in.row + in.fa;
    const std::size_t ib = static_cast<std::size_t>(in.pair_db[p]) * in.row + fb;
    const Batch ar(in.zr[ia]), ai(in.zi[ia]);
    const Batch br = Batch::load_unaligned(in.zr + ib), bi = Batch::load_unaligned(in.zi + ib);
    const Batch tr = xsimd::fms(ar, br, ai * bi);  // Z_a Z_b
    const Batch ti = xsimd::fma(ar, bi, ai * br);
    const Batch ur = xsimd::fma(br, ar, bi * ai);  // Z_b conj(Z_a)
    const Batch ui = xsimd::fms(bi, ar, br * ai);
    s0r = s0r + tr;
    s0i = s0i + ti;
    d0r = d0r + ur;
    d0i = d0i + ui;
    if constexpr (kKinematics) {
      const Batch kxa(in.kx[ia]), kya(in.ky[ia]);
      const Batch kxb = Batch::load_unaligned(in.kx + ib), kyb = Batch::load_unaligned(in.ky + ib);
      const Batch kxs = kxa + kxb, kys = kya + kyb;
      sxr = xsimd::fma(kxs, tr, sxr);
      sxi = xsimd::fma(kxs, ti, sxi);
      syr = xsimd::fma(kys, tr, syr);
      syi = xsimd::fma(kys, ti, syi);
      const Batch kxd = kxb - kxa, kyd = kyb - kya;
      dxr = xsimd::fma(kxd, ur, dxr);
      dxi = xsimd::fma(kxd, ui, dxi);
      dyr = xsimd::fma(kyd, ur, dyr);
      dyi = xsimd::fma(kyd, ui, dyi);
    }
  }
  apply_pair_term<true, kKinematics>(in, q, j, s0r, s0i, sxr, sxi, syr, syi, out);
  apply_pair_term<false, kKinematics>(in, q, j, d0r, d0i, dxr, dxi, dyr, dyi, out);
}

template <bool kKinematics>
void pair_sums_row_impl(const PairSumRow& in, double* out) {
  for (std::size_t q = 0; q < in.nq; ++q) {
    for (std::size_t j = 0; j < in.n; j += kLanes) {
      pair_terms<kKinematics>(in, q, j, out);
    }
  }
}

}  // namespace

void pair_sums_row(const PairSumRow& in, double* out) {
  if (in.kinematics) {
    pair_sums_row_impl<true>(in, out);
  } else {
    pair_sums_row_impl<false>(in, out);
  }
}

void first_order_phasors(const FirstOrderCells& cells, double x, double y, double* pr, double* pi) {
  const std::size_t n = cells.n_directions * cells.n_freq;  // a multiple of the lanes
  const Batch vx(x), vy(y);
  const double bound = cells.max_abs_kx * __builtin_fabs(x) + cells.max_abs_ky * __builtin_fabs(y) +
                       cells.max_abs_phase;
  const bool short_sincos = bound <= 0.5 * kSincosVectorLimit;
  for (std::size_t i = 0; i < n; i += kLanes) {
    const Batch phase = xsimd::fma(Batch::load_unaligned(cells.kx + i), vx,
                                   xsimd::fma(Batch::load_unaligned(cells.ky + i), vy,
                                              Batch::load_unaligned(cells.phase + i)));
    Batch sn, cs;
    if (short_sincos) {
      sincos4_short(phase, sn, cs);
    } else {
      sincos4_checked(phase, sn, cs);
    }
    const Batch a = Batch::load_unaligned(cells.amplitude + i);
    (a * cs).store_unaligned(pr + i);
    (a * sn).store_unaligned(pi + i);
  }
}

void tracked_first_order_sums(const FirstOrderCells& cells, bool rotate, double dx, double dy,
                              const double* wr, const double* wi, double* pr, double* pi,
                              double* sums) {
  const std::size_t nf = cells.n_freq;
  const Batch vdx(dx), vdy(dy);
  for (std::size_t f = 0; f < nf; f += kLanes) {
    TrackedSums sums_f;
    for (std::size_t d = 0; d < cells.n_directions; ++d) {
      const std::size_t i = d * nf + f;
      const Batch kx = Batch::load_unaligned(cells.kx + i);
      const Batch ky = Batch::load_unaligned(cells.ky + i);
      Batch p_r = Batch::load_unaligned(pr + i), p_i = Batch::load_unaligned(pi + i);
      if (rotate) {
        const Batch e = xsimd::fma(kx, vdx, ky * vdy);
        const Batch z = e * e;
        Batch pc(1.0 / factorial(8));
        pc = xsimd::fma(pc, z, Batch(-1.0 / factorial(6)));
        pc = xsimd::fma(pc, z, Batch(1.0 / factorial(4)));
        pc = xsimd::fma(pc, z, Batch(-1.0 / factorial(2)));
        const Batch c = xsimd::fma(z, pc, Batch(1.0));
        Batch ps(1.0 / factorial(9));
        ps = xsimd::fma(ps, z, Batch(-1.0 / factorial(7)));
        ps = xsimd::fma(ps, z, Batch(1.0 / factorial(5)));
        ps = xsimd::fma(ps, z, Batch(-1.0 / factorial(3)));
        const Batch s = xsimd::fma(e * z, ps, e);
        const Batch nr = xsimd::fms(p_r, c, p_i * s);
        const Batch ni = xsimd::fma(p_r, s, p_i * c);
        p_r = nr;
        p_i = ni;
        p_r.store_unaligned(pr + i);
        p_i.store_unaligned(pi + i);
      }
      sums_f.add(kx, ky, p_r, p_i);
    }
    sums_f.store(sums, nf, f, wr, wi);
  }
}

void cell_rotations(const FirstOrderCells& cells, double sx, double sy, double* rr, double* ri) {
  const std::size_t n = cells.n_directions * cells.n_freq;
  const Batch vx(sx), vy(sy);
  const double bound =
      cells.max_abs_kx * __builtin_fabs(sx) + cells.max_abs_ky * __builtin_fabs(sy);
  for (std::size_t i = 0; i < n; i += kLanes) {
    const Batch e = xsimd::fma(Batch::load_unaligned(cells.kx + i), vx,
                               Batch::load_unaligned(cells.ky + i) * vy);
    Batch sn, cs;
    if (bound <= kTrackMaxAngle) {
      // The Taylor polynomials of tracked_first_order_sums (no reduction needed).
      const Batch z = e * e;
      Batch pc(1.0 / factorial(8));
      pc = xsimd::fma(pc, z, Batch(-1.0 / factorial(6)));
      pc = xsimd::fma(pc, z, Batch(1.0 / factorial(4)));
      pc = xsimd::fma(pc, z, Batch(-1.0 / factorial(2)));
      cs = xsimd::fma(z, pc, Batch(1.0));
      Batch ps(1.0 / factorial(9));
      ps = xsimd::fma(ps, z, Batch(-1.0 / factorial(7)));
      ps = xsimd::fma(ps, z, Batch(1.0 / factorial(5)));
      ps = xsimd::fma(ps, z, Batch(-1.0 / factorial(3)));
      sn = xsimd::fma(e * z, ps, e);
    } else if (bound <= 0.5 * kSincosVectorLimit) {
      sincos4_short(e, sn, cs);
    } else {
      sincos4_checked(e, sn, cs);
    }
    cs.store_unaligned(rr + i);
    sn.store_unaligned(ri + i);
  }
}

void chained_first_order_sums(const FirstOrderCells& cells, const double* rr, const double* ri,
                              double ex, double ey, const double* prev_r, const double* prev_i,
                              const double* wr, const double* wi, double* pr, double* pi,
                              double* sums) {
  const std::size_t nf = cells.n_freq;
  const bool correct = ex != 0.0 || ey != 0.0;
  const Batch vex(ex), vey(ey);
  for (std::size_t f = 0; f < nf; f += kLanes) {
    TrackedSums sums_f;
    for (std::size_t d = 0; d < cells.n_directions; ++d) {
      const std::size_t i = d * nf + f;
      const Batch kx = Batch::load_unaligned(cells.kx + i);
      const Batch ky = Batch::load_unaligned(cells.ky + i);
      Batch r_r = Batch::load_unaligned(rr + i), r_i = Batch::load_unaligned(ri + i);
      if (correct) {
        // R (1 + i eps)
        const Batch eps = xsimd::fma(kx, vex, ky * vey);
        const Batch cr = xsimd::fnma(r_i, eps, r_r);
        r_i = xsimd::fma(r_r, eps, r_i);
        r_r = cr;
      }
      const Batch q_r = Batch::load_unaligned(prev_r + i), q_i = Batch::load_unaligned(prev_i + i);
      const Batch p_r = xsimd::fms(q_r, r_r, q_i * r_i);
      const Batch p_i = xsimd::fma(q_r, r_i, q_i * r_r);
      p_r.store_unaligned(pr + i);
      p_i.store_unaligned(pi + i);
      sums_f.add(kx, ky, p_r, p_i);
    }
    sums_f.store(sums, nf, f, wr, wi);
  }
}

void exp_avx2(const double* x, double* y, std::size_t n) {
  std::size_t i = 0;
  for (; i + kLanes <= n; i += kLanes)
    exp_poly(Batch::load_unaligned(x + i)).store_unaligned(y + i);
  if (i < n) {
    alignas(32) double in[kLanes] = {0.0, 0.0, 0.0, 0.0}, out[kLanes];
    for (std::size_t j = i; j < n; ++j) in[j - i] = x[j];
    exp_poly(Batch::load_aligned(in)).store_aligned(out);
    for (std::size_t j = i; j < n; ++j) y[j] = out[j - i];
  }
}

void first_order_profiles(const FrequencyProfiles& freq, const double* sums, double ze,
                          double depth, double g, double rho, double* out) {
  const std::size_t nf = freq.n_freq;
  Batch ux(0.0), uy(0.0), uz(0.0), ax(0.0), ay(0.0), az(0.0), p(0.0);
  const Batch vze(ze), v2h(ze + 2.0 * depth);
  for (std::size_t f = 0; f < nf; f += kLanes) {
    const Batch vk = Batch::load_unaligned(freq.k + f);
    const Batch factor = Batch::load_unaligned(freq.depth_factor + f);
    // up = e^{k ze} and down = e^{-k (ze + 2h)} by exp_poly (no division) while both arguments
    // are within its range; else down = e^{-2kh} / up with xsimd's exp (directly where up
    // underflows).
    const Batch arg_up = vk * vze, arg_down = -(vk * v2h);
    Batch up, down;
    if (xsimd::all(xsimd::min(arg_up, arg_down) >= Batch(-kExpPolyLimit))) {
      up = exp_poly(arg_up);
      down = exp_poly(arg_down);
    } else {
      up = xsimd::exp(arg_up);
      down = Batch::load_unaligned(freq.e2kh + f) / up;
      if (xsimd::any(up < Batch(1e-290))) down = xsimd::exp(arg_down);
    }
    const Batch cz = (up + down) * factor, sz = (up - down) * factor;
    const Batch gw = Batch::load_unaligned(freq.g_over_omega + f);
    const Batch czw = cz * gw;
    const Batch c = Batch::load_unaligned(sums + f), s = Batch::load_unaligned(sums + nf + f);
    ux = xsimd::fma(czw, Batch::load_unaligned(sums + 2 * nf + f), ux);
    uy = xsimd::fma(czw, Batch::load_unaligned(sums + 3 * nf + f), uy);
    uz = xsimd::fma(sz * gw * vk, s, uz);
    ax = xsimd::fma(cz, Batch::load_unaligned(sums + 4 * nf + f), ax);
    ay = xsimd::fma(cz, Batch::load_unaligned(sums + 5 * nf + f), ay);
    az = xsimd::fma(sz * vk, c, az);
    p = xsimd::fma(cz, c, p);
  }
  out[0] = xsimd::hadd(ux);
  out[1] = xsimd::hadd(uy);
  out[2] = xsimd::hadd(uz);
  out[3] = g * xsimd::hadd(ax);
  out[4] = g * xsimd::hadd(ay);
  out[5] = -g * xsimd::hadd(az);
  out[6] = rho * g * xsimd::hadd(p);
}

void rotate_and_sum(double* cr, double* ci, const double* rr, const double* ri, std::size_t n,
                    std::size_t n_steps, double* out) {
  for (std::size_t i = 0; i < n_steps; ++i) {
    Batch s0(0.0), s1(0.0);
    std::size_t q = 0;
    auto step = [&](std::size_t q, Batch& sum) {
      const Batch a = Batch::load_unaligned(cr + q), b = Batch::load_unaligned(ci + q);
      const Batch c = Batch::load_unaligned(rr + q), d = Batch::load_unaligned(ri + q);
      sum = sum + a;
      xsimd::fma(a, c, -(b * d)).store_unaligned(cr + q);
      xsimd::fma(a, d, b * c).store_unaligned(ci + q);
    };
    for (; q + 2 * kLanes <= n; q += 2 * kLanes) {
      step(q, s0);
      step(q + kLanes, s1);
    }
    if (q < n) step(q, s0);
    out[i] = xsimd::hadd(s0 + s1);
  }
}

namespace {

// Four lanes of a per-component array from element i on, the lanes past n copies of the last
// element (finite values for lanes whose results are not used).
inline Batch load_lanes(const double* p, std::size_t i, std::size_t n) {
  if (i + kLanes <= n) return Batch::load_unaligned(p + i);
  alignas(32) double v[kLanes];
  for (std::size_t k = 0; k < kLanes; ++k) v[k] = p[i + k < n ? i + k : n - 1];
  return Batch::load_aligned(v);
}

// Complex product (ar + i ai)(br + i bi) as the scalar code forms it.
inline void cmul(Batch ar, Batch ai, Batch br, Batch bi, Batch& r, Batch& i) {
  r = ar * br - ai * bi;
  i = ar * bi + ai * br;
}

// One pair wave of four lanes: its amplitude a (re, im), K_y and k_x = sqrt(K^2 - K_y^2) and
// whether it propagates, from its paddle term, bound potential and cosh-cosh integral
// (add_wave of spurious_free_waves).
struct WaveLanes {
  Batch ar, ai, ky, kx, abs_a;
  xsimd::batch_bool<double, Arch> propagates;
};
inline WaveLanes pair_wave(const FreeWaveTerm& term, Batch paddle_r, Batch paddle_i, Batch ky,
                           Batch bound_kx, Batch pot_r, Batch pot_i, Batch cc, Batch prod_r,
                           Batch prod_i) {
  WaveLanes w;
  const Batch big_k(term.big_k);
  const Batch k2 = big_k * big_k, ky2 = ky * ky;
  w.propagates = !(k2 <= ky2);
  w.ky = ky;
  w.kx = xsimd::sqrt(xsimd::select(w.propagates, k2 - ky2, Batch(1.0)));
  const Batch s = bound_kx * cc;
  const Batch bp_r = pot_r * s, bp_i = pot_i * s;
  const Batch rem_r = paddle_r + bp_i, rem_i = paddle_i - bp_r;
  const Batch r = Batch(term.mode_factor) * big_k / w.kx;
  cmul(rem_r * r, rem_i * r, prod_r, prod_i, w.ar, w.ai);
  w.abs_a = xsimd::sqrt(w.ar * w.ar + w.ai * w.ai);
  return w;
}

constexpr double kStencilGuard = 1e-9;

// The lanes of one term after pair_wave: kinds and values into out (the term's arrays from
// element i0), the stencils of the waves that fit spread onto the lattice (as spread_pending
// does it but for theta), wave after wave in lane order.
inline void spread_lanes(const FreeWavePairs& in, const FreeWaveTerm& term, const WaveLanes& w,
                         std::size_t i0, std::size_t count, const FreeWaveOut& out) {
  constexpr int p = kFreeWaveStencil;
  static_assert(p % 2 == 0);
  // theta by xsimd's atan2 (at most 3 units in the last place from libm's over 2e6 random
  // arguments of this kind, measured when it was written); where
  // t is within kStencilGuard of a whole number, from libm, so that the stencil is the one
  // libm's theta gives (|theta error| / spacing is below 1e-10 for spacings above 1e-5).
  const Batch spacing(term.spacing);
  Batch t = xsimd::atan2(w.ky, w.kx) / spacing;
  Batch floor_t = xsimd::floor(t);
  const auto near =
      (t - floor_t < Batch(kStencilGuard)) || (t - floor_t > Batch(1.0 - kStencilGuard));
  if (xsimd::any(near && w.propagates)) {
    alignas(32) double kx[kLanes], ky[kLanes], tv[kLanes];
    w.kx.store_aligned(kx);
    w.ky.store_aligned(ky);
    t.store_aligned(tv);
    for (std::size_t k = 0; k < kLanes; ++k) tv[k] = __builtin_atan2(ky[k], kx[k]) / term.spacing;
    t = xsimd::select(near, Batch::load_aligned(tv), t);
    floor_t = xsimd::floor(t);
  }
  const Batch base = floor_t - Batch(static_cast<double>(p / 2 - 1));
  const auto fits =
      w.propagates && base >= Batch(static_cast<double>(-term.half)) &&
      base + Batch(static_cast<double>(p - 1)) <= Batch(static_cast<double>(term.half));
  w.ar.store_unaligned(out.a_r + i0);
  w.ai.store_unaligned(out.a_i + i0);
  w.ky.store_unaligned(out.k_y + i0);
  w.abs_a.store_unaligned(out.abs_a + i0);
  alignas(32) double kind[kLanes], first[kLanes];
  xsimd::select(w.propagates, xsimd::select(fits, Batch(1.0), Batch(2.0)), Batch(0.0))
      .store_aligned(kind);
  for (std::size_t k = 0; k < count; ++k) out.kind[i0 + k] = static_cast<signed char>(kind[k]);
  if (!xsimd::any(fits)) return;
  (base + Batch(static_cast<double>(term.half))).store_aligned(first);
  Batch sn, cs;
  sincos4_checked(xsimd::select(fits, w.kx * Batch(in.x_c) + w.ky * Batch(in.y_c), Batch(0.0)), sn,
                  cs);
  // b = a e^{i K . x_c}
  const Batch br = w.ar * cs - w.ai * sn, bi = w.ar * sn + w.ai * cs;
  // L_i(u) = w_i prod_{k != i} (u - k), by prefix and suffix products.
  const Batch u = xsimd::select(fits, t - base, Batch(0.0));
  Batch prefix[p], suffix[p];
  prefix[0] = Batch(1.0);
  suffix[p - 1] = Batch(1.0);
  for (int i = 1; i < p; ++i) prefix[i] = prefix[i - 1] * (u - Batch(static_cast<double>(i - 1)));
  for (int i = p - 2; i >= 0; --i) {
    suffix[i] = suffix[i + 1] * (u - Batch(static_cast<double>(i + 1)));
  }
  // Per wave (lane) the (re, im) of its nodes i and i + 1 in one batch: unpack the lanes of
  // re and im, then pair the 128-bit halves of nodes i and i + 1.
  __m256d add[kLanes][p / 2];
  for (int i = 0; i < p; i += 2) {
    const Batch w0 = Batch(in.lagrange_w[i]) * prefix[i] * suffix[i];
    const Batch w1 = Batch(in.lagrange_w[i + 1]) * prefix[i + 1] * suffix[i + 1];
    const __m256d r0 = br * w0, i0v = bi * w0, r1 = br * w1, i1v = bi * w1;
    const __m256d lo0 = _mm256_unpacklo_pd(r0, i0v), hi0 = _mm256_unpackhi_pd(r0, i0v);
    const __m256d lo1 = _mm256_unpacklo_pd(r1, i1v), hi1 = _mm256_unpackhi_pd(r1, i1v);
    add[0][i / 2] = _mm256_permute2f128_pd(lo0, lo1, 0x20);
    add[1][i / 2] = _mm256_permute2f128_pd(hi0, hi1, 0x20);
    add[2][i / 2] = _mm256_permute2f128_pd(lo0, lo1, 0x31);
    add[3][i / 2] = _mm256_permute2f128_pd(hi0, hi1, 0x31);
  }
  for (std::size_t k = 0; k < count; ++k) {
    if (kind[k] != 1.0) continue;
    double* node = term.nodes + 2 * static_cast<std::ptrdiff_t>(first[k]);
    for (int j = 0; j < p / 2; ++j) {
      _mm256_storeu_pd(node + 4 * j, _mm256_add_pd(_mm256_loadu_pd(node + 4 * j), add[k][j]));
    }
  }
}

}  // namespace

void free_wave_pairs(const FreeWavePairs& in, const FreeWaveLists& out) {
  const std::size_t n = in.n_lo;
  const FreeWaveComponents& lo = in.lo;
  const FreeWaveComponents& hi = in.hi;
  const Batch zero(0.0), half_b(0.5);
  const Batch h_sr(*hi.sigma_r), h_si(*hi.sigma_i), h_ar(*hi.alpha_r), h_ai(*hi.alpha_i),
      h_be(*hi.beta), h_gr(*hi.gamma_r), h_gi(*hi.gamma_i), h_kx(*hi.kx), h_ky(*hi.ky),
      h_mr(*hi.amp_r), h_mi(*hi.amp_i);
  for (std::size_t i = 0; i < n; i += kLanes) {
    const std::size_t count = i + kLanes <= n ? kLanes : n - i;
    const Batch sr = load_lanes(lo.sigma_r, i, n), si = load_lanes(lo.sigma_i, i, n);
    const Batch ar = load_lanes(lo.alpha_r, i, n), ai = load_lanes(lo.alpha_i, i, n);
    const Batch be = load_lanes(lo.beta, i, n);
    const Batch gr = load_lanes(lo.gamma_r, i, n), gi = load_lanes(lo.gamma_i, i, n);
    const Batch kx = load_lanes(lo.kx, i, n), ky = load_lanes(lo.ky, i, n);
    const Batch mr = load_lanes(lo.amp_r, i, n), mi = load_lanes(lo.amp_i, i, n);
    Batch g[FreeWavePairs::kEntryValues];
    for (std::size_t q = 0; q < FreeWavePairs::kEntryValues; ++q)
      g[q] = load_lanes(in.entry[q], i, n);
    {
      // Sum wave: paddle = 0.5 (fg(hi, lo) + fg(lo, hi)), fg(a, b) = sigma_a ((-Re alpha_b,
      // ky_a beta_b - Im alpha_b) J1_b + gamma_b J2_b) with b's paddle integrals at the bin.
      const FreeWaveTerm& t = in.sum;
      Batch f1r, f1i, f2r, f2i;
      {
        const Batch t1r = -ar, t1i = h_ky * be - ai;
        const Batch j1(t.j1_lo), j2(t.j2_lo);
        const Batch t4r = (t1r * j1 - t1i * zero) + gr * j2;
        const Batch t4i = (t1r * zero + t1i * j1) + gi * j2;
        cmul(h_sr, h_si, t4r, t4i, f1r, f1i);
      }
      {
        const Batch t1r = -h_ar, t1i = ky * h_be - h_ai;
        const Batch j1(t.j1_hi), j2(t.j2_hi);
        const Batch t4r = (t1r * j1 - t1i * zero) + h_gr * j2;
        const Batch t4i = (t1r * zero + t1i * j1) + h_gi * j2;
        cmul(sr, si, t4r, t4i, f2r, f2i);
      }
      Batch pr, pi;
      cmul(h_mr, h_mi, mr, mi, pr, pi);
      const WaveLanes w = pair_wave(t, half_b * (f1r + f2r), half_b * (f1i + f2i), h_ky + ky,
                                    h_kx + kx, g[0], g[1], g[2], pr, pi);
      spread_lanes(in, t, w, i, count, out.sum);
    }
    {
      // Difference wave: paddle = 0.5 (sigma_hi ((-conj(alpha_lo) + i ky_hi beta_lo) J1_lo +
      // conj(gamma_lo) J2_lo) + conj(sigma_lo) ((-alpha_hi + conj(i ky_lo) beta_hi) J1_hi +
      // gamma_hi J2_hi)), the amplitude product a_hi conj(a_lo).
      const FreeWaveTerm& t = in.diff;
      Batch f1r, f1i, f2r, f2i;
      {
        const Batch u3r = -ar + (zero * h_ky) * be, u3i = ai + h_ky * be;
        const Batch j1(t.j1_lo), j2(t.j2_lo);
        const Batch u6r = u3r * j1 + gr * j2, u6i = u3i * j1 + (-gi) * j2;
        cmul(h_sr, h_si, u6r, u6i, f1r, f1i);
      }
      {
        const Batch v3r = -h_ar + (zero * ky) * h_be, v3i = -h_ai + (-ky) * h_be;
        const Batch j1(t.j1_hi), j2(t.j2_hi);
        const Batch v6r = v3r * j1 + h_gr * j2, v6i = v3i * j1 + h_gi * j2;
        cmul(sr, -si, v6r, v6i, f2r, f2i);
      }
      Batch pr, pi;
      cmul(h_mr, h_mi, mr, -mi, pr, pi);
      const WaveLanes w = pair_wave(t, half_b * (f1r + f2r), half_b * (f1i + f2i), h_ky - ky,
                                    h_kx - kx, g[3], g[4], g[5], pr, pi);
      spread_lanes(in, t, w, i, count, out.diff);
    }
  }
}

}  // namespace basintwin::waves::detail
