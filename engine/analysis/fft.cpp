#include "engine/analysis/fft.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <stdexcept>
#include <string>

namespace basintwin::analysis::detail {

namespace {

using cd = std::complex<double>;

// One decimation-in-frequency Stockham stage of radix p: for each of the s interleaved
// sub-transforms t of length n = p m, element q at x[t + s q],
//   y[t + s (p q + r)] = w^{q r} sum_{r'} x[t + s (q + r' m)] e^{-2 pi i r r'/p},  w = e^{-2 pi
//   i/n},
// which leaves p s interleaved sub-transforms of length m and, after the last stage, the
// spectrum in natural order. The inverse uses the conjugate roots. Arrays are split
// (re, im); the inner loop over t runs over contiguous doubles.
struct StageArgs {
  std::size_t m, s;
  const double* wr;  // twiddles, (r - 1) * m + q
  const double* wi;
  const double* xr;
  const double* xi;
  double* yr;
  double* yi;
};

#define BT_ALWAYS_INLINE inline __attribute__((always_inline))

// (ar + i ai)(br + i bi) into (cr, ci).
#define BT_CMUL(cr, ci, ar, ai, br, bi)           \
  do {                                            \
    const double cr_ = (ar) * (br) - (ai) * (bi); \
    ci = (ar) * (bi) + (ai) * (br);               \
    cr = cr_;                                     \
  } while (0)

template <bool Inverse>
BT_ALWAYS_INLINE void radix2(const StageArgs& a) {
  const std::size_t m = a.m, s = a.s;
  for (std::size_t q = 0; q < m; ++q) {
    const double w1r = a.wr[q], w1i = Inverse ? -a.wi[q] : a.wi[q];
    const double *xr = a.xr + s * q, *xi = a.xi + s * q;
    double *yr = a.yr + 2 * s * q, *yi = a.yi + 2 * s * q;
    for (std::size_t t = 0; t < s; ++t) {
      const double r0 = xr[t], i0 = xi[t], r1 = xr[t + s * m], i1 = xi[t + s * m];
      yr[t] = r0 + r1;
      yi[t] = i0 + i1;
      BT_CMUL(yr[t + s], yi[t + s], r0 - r1, i0 - i1, w1r, w1i);
    }
  }
}

template <bool Inverse>
BT_ALWAYS_INLINE void radix3(const StageArgs& a) {
  constexpr double kSin = Inverse ? -0.86602540378443864676 : 0.86602540378443864676;
  const std::size_t m = a.m, s = a.s;
  for (std::size_t q = 0; q < m; ++q) {
    const double w1r = a.wr[q], w1i = Inverse ? -a.wi[q] : a.wi[q];
    const double w2r = a.wr[m + q], w2i = Inverse ? -a.wi[m + q] : a.wi[m + q];
    const double *xr = a.xr + s * q, *xi = a.xi + s * q;
    double *yr = a.yr + 3 * s * q, *yi = a.yi + 3 * s * q;
    for (std::size_t t = 0; t < s; ++t) {
      const double r0 = xr[t], i0 = xi[t];
      const double r1 = xr[t + s * m], i1 = xi[t + s * m];
      const double r2 = xr[t + 2 * s * m], i2 = xi[t + 2 * s * m];
      const double sr = r1 + r2, si = i1 + i2;
      const double mr = r0 - 0.5 * sr, mi = i0 - 0.5 * si;
      // d = (a1 - a2) * (-i sin(2 pi/3)) forward, (+i) inverse
      const double dr = kSin * (i1 - i2), di = -kSin * (r1 - r2);
      yr[t] = r0 + sr;
      yi[t] = i0 + si;
      BT_CMUL(yr[t + s], yi[t + s], mr + dr, mi + di, w1r, w1i);
      BT_CMUL(yr[t + 2 * s], yi[t + 2 * s], mr - dr, mi - di, w2r, w2i);
    }
  }
}

template <bool Inverse>
BT_ALWAYS_INLINE void radix4(const StageArgs& a) {
  const std::size_t m = a.m, s = a.s;
  for (std::size_t q = 0; q < m; ++q) {
    const double w1r = a.wr[q], w1i = Inverse ? -a.wi[q] : a.wi[q];
    const double w2r = a.wr[m + q], w2i = Inverse ? -a.wi[m + q] : a.wi[m + q];
    const double w3r = a.wr[2 * m + q], w3i = Inverse ? -a.wi[2 * m + q] : a.wi[2 * m + q];
    const double *xr = a.xr + s * q, *xi = a.xi + s * q;
    double *yr = a.yr + 4 * s * q, *yi = a.yi + 4 * s * q;
    for (std::size_t t = 0; t < s; ++t) {
      const double r0 = xr[t], i0 = xi[t];
      const double r1 = xr[t + s * m], i1 = xi[t + s * m];
      const double r2 = xr[t + 2 * s * m], i2 = xi[t + 2 * s * m];
      const double r3 = xr[t + 3 * s * m], i3 = xi[t + 3 * s * m];
      const double b0r = r0 + r2, b0i = i0 + i2, b1r = r0 - r2, b1i = i0 - i2;
      const double b2r = r1 + r3, b2i = i1 + i3;
      // b3 = (a1 - a3) * (-i) forward, (+i) inverse
      const double b3r = Inverse ? -(i1 - i3) : (i1 - i3);
      const double b3i = Inverse ? (r1 - r3) : -(r1 - r3);
      yr[t] = b0r + b2r;
      yi[t] = b0i + b2i;
      BT_CMUL(yr[t + s], yi[t + s], b1r + b3r, b1i + b3i, w1r, w1i);
      BT_CMUL(yr[t + 2 * s], yi[t + 2 * s], b0r - b2r, b0i - b2i, w2r, w2i);
      BT_CMUL(yr[t + 3 * s], yi[t + 3 * s], b1r - b3r, b1i - b3i, w3r, w3i);
    }
  }
}

template <bool Inverse>
BT_ALWAYS_INLINE void radix5(const StageArgs& a) {
  constexpr double kC1 = 0.30901699437494742410;   // cos(2 pi / 5)
  constexpr double kC2 = -0.80901699437494742410;  // cos(4 pi / 5)
  constexpr double kS1 = Inverse ? -0.95105651629515357212 : 0.95105651629515357212;
  constexpr double kS2 = Inverse ? -0.58778525229247312917 : 0.58778525229247312917;
  const std::size_t m = a.m, s = a.s;
  for (std::size_t q = 0; q < m; ++q) {
    double wr[4], wi[4];
    for (int r = 0; r < 4; ++r) {
      wr[r] = a.wr[r * m + q];
      wi[r] = Inverse ? -a.wi[r * m + q] : a.wi[r * m + q];
    }
    const double *xr = a.xr + s * q, *xi = a.xi + s * q;
    double *yr = a.yr + 5 * s * q, *yi = a.yi + 5 * s * q;
    for (std::size_t t = 0; t < s; ++t) {
      const double r0 = xr[t], i0 = xi[t];
      const double r1 = xr[t + s * m], i1 = xi[t + s * m];
      const double r2 = xr[t + 2 * s * m], i2 = xi[t + 2 * s * m];
      const double r3 = xr[t + 3 * s * m], i3 = xi[t + 3 * s * m];
      const double r4 = xr[t + 4 * s * m], i4 = xi[t + 4 * s * m];
      const double t1r = r1 + r4, t1i = i1 + i4, t2r = r2 + r3, t2i = i2 + i3;
      const double t3r = r1 - r4, t3i = i1 - i4, t4r = r2 - r3, t4i = i2 - i3;
      const double c1r = r0 + kC1 * t1r + kC2 * t2r, c1i = i0 + kC1 * t1i + kC2 * t2i;
      const double c2r = r0 + kC2 * t1r + kC1 * t2r, c2i = i0 + kC2 * t1i + kC1 * t2i;
      // d1 = -i (s1 t3 + s2 t4), d2 = -i (s2 t3 - s1 t4) forward; the signs of s flip inverse
      const double e1r = kS1 * t3r + kS2 * t4r, e1i = kS1 * t3i + kS2 * t4i;
      const double e2r = kS2 * t3r - kS1 * t4r, e2i = kS2 * t3i - kS1 * t4i;
      const double d1r = e1i, d1i = -e1r, d2r = e2i, d2i = -e2r;
      yr[t] = r0 + t1r + t2r;
      yi[t] = i0 + t1i + t2i;
      BT_CMUL(yr[t + s], yi[t + s], c1r + d1r, c1i + d1i, wr[0], wi[0]);
      BT_CMUL(yr[t + 2 * s], yi[t + 2 * s], c2r + d2r, c2i + d2i, wr[1], wi[1]);
      BT_CMUL(yr[t + 3 * s], yi[t + 3 * s], c2r - d2r, c2i - d2i, wr[2], wi[2]);
      BT_CMUL(yr[t + 4 * s], yi[t + 4 * s], c1r - d1r, c1i - d1i, wr[3], wi[3]);
    }
  }
}

// One entry point per radix and direction, compiled for AVX-512, AVX2 and baseline x86-64.
#if defined(__x86_64__) && defined(__GNUC__)
#define BT_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#else
#define BT_CLONES
#endif
BT_CLONES void stage2f(const StageArgs& a) { radix2<false>(a); }
BT_CLONES void stage2b(const StageArgs& a) { radix2<true>(a); }
BT_CLONES void stage3f(const StageArgs& a) { radix3<false>(a); }
BT_CLONES void stage3b(const StageArgs& a) { radix3<true>(a); }
BT_CLONES void stage4f(const StageArgs& a) { radix4<false>(a); }
BT_CLONES void stage4b(const StageArgs& a) { radix4<true>(a); }
BT_CLONES void stage5f(const StageArgs& a) { radix5<false>(a); }
BT_CLONES void stage5b(const StageArgs& a) { radix5<true>(a); }

// The real transform's post- and pre-processing (RealFftPlan below) on plain doubles, so that
// they vectorise; spectrum is the half spectrum as interleaved (re, im) pairs, the layout of
// std::complex<double>[h + 1].
BT_CLONES void real_forward_post(const double* zr, const double* zi, const double* wr,
                                 const double* wi, std::size_t h, double* spectrum) {
  spectrum[0] = zr[0] + zi[0];
  spectrum[1] = 0.0;
  spectrum[2 * h] = zr[0] - zi[0];
  spectrum[2 * h + 1] = 0.0;
  for (std::size_t k = 1; k < h; ++k) {
    // a = Z_k, b = conj Z_{h-k}; e = (a + b)/2, o = (a - b)/(2i); X_k = e + w_k o
    const double ar = zr[k], ai = zi[k], br = zr[h - k], bi = -zi[h - k];
    const double er = 0.5 * (ar + br), ei = 0.5 * (ai + bi);
    const double dr = 0.5 * (ar - br), di = 0.5 * (ai - bi);
    const double o_r = di, o_i = -dr;
    spectrum[2 * k] = er + (wr[k] * o_r - wi[k] * o_i);
    spectrum[2 * k + 1] = ei + (wr[k] * o_i + wi[k] * o_r);
  }
}

BT_CLONES void real_inverse_pre(const double* spectrum, const double* wr, const double* wi,
                                std::size_t h, double* zr, double* zi) {
  const double x0 = spectrum[0], xh = spectrum[2 * h];
  zr[0] = 0.5 * (x0 + xh);
  zi[0] = 0.5 * (x0 - xh);
  for (std::size_t k = 1; k < h; ++k) {
    // a = X_k, b = conj X_{h-k}; e = (a + b)/2, o = (a - b) conj(w_k)/2; Z_k = e + i o
    const double ar = spectrum[2 * k], ai = spectrum[2 * k + 1];
    const double br = spectrum[2 * (h - k)], bi = -spectrum[2 * (h - k) + 1];
    const double er = 0.5 * (ar + br), ei = 0.5 * (ai + bi);
    const double dr = 0.5 * (ar - br), di = 0.5 * (ai - bi);
    const double o_r = dr * wr[k] - di * -wi[k], o_i = dr * -wi[k] + di * wr[k];
    zr[k] = er - o_i;
    zi[k] = ei + o_r;
  }
}

}  // namespace

bool ComplexFftPlan::supports(std::size_t n) {
  if (n == 0) return false;
  for (std::size_t p : {2u, 3u, 5u}) {
    while (n % p == 0) n /= p;
  }
  return n == 1;
}

ComplexFftPlan::ComplexFftPlan(std::size_t n) : n_(n) {
  if (!supports(n)) {
    throw std::invalid_argument("ComplexFftPlan: length " + std::to_string(n) +
                                " has a prime factor above 5 (or is 0)");
  }
  std::size_t rest = n, s = 1;
  while (rest > 1) {
    int p = 5;
    if (rest % 4 == 0) {
      p = 4;
    } else if (rest % 2 == 0) {
      p = 2;
    } else if (rest % 3 == 0) {
      p = 3;
    }
    Stage stage{p, rest / static_cast<std::size_t>(p), s, {}, {}};
    stage.twiddle_re.resize(stage.m * static_cast<std::size_t>(p - 1));
    stage.twiddle_im.resize(stage.twiddle_re.size());
    for (int r = 1; r < p; ++r) {
      for (std::size_t q = 0; q < stage.m; ++q) {
        // Reduce q r modulo the stage length first so that the angle stays accurate.
        const std::size_t k = (q * static_cast<std::size_t>(r)) % rest;
        const double angle =
            -2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(rest);
        const std::size_t at = static_cast<std::size_t>(r - 1) * stage.m + q;
        stage.twiddle_re[at] = std::cos(angle);
        stage.twiddle_im[at] = std::sin(angle);
      }
    }
    stages_.push_back(std::move(stage));
    rest /= static_cast<std::size_t>(p);
    s *= static_cast<std::size_t>(p);
  }
}

void ComplexFftPlan::run(bool inverse, ConstSplit in, Split out, Split work) const {
  if (stages_.empty()) {
    out.re[0] = in.re[0];
    out.im[0] = in.im[0];
    return;
  }
  // Ping-pong between out and work so that the last stage writes out.
  ConstSplit src = in;
  Split dst = stages_.size() % 2 == 1 ? out : work;
  for (const Stage& st : stages_) {
    const StageArgs a{st.m,   st.s,  st.twiddle_re.data(), st.twiddle_im.data(), src.re, src.im,
                      dst.re, dst.im};
    switch (st.radix) {
      case 2:
        inverse ? stage2b(a) : stage2f(a);
        break;
      case 3:
        inverse ? stage3b(a) : stage3f(a);
        break;
      case 4:
        inverse ? stage4b(a) : stage4f(a);
        break;
      default:
        inverse ? stage5b(a) : stage5f(a);
        break;
    }
    src = {dst.re, dst.im};
    dst = dst.re == out.re ? work : out;
  }
}

void ComplexFftPlan::forward(ConstSplit in, Split out, Split work) const {
  run(false, in, out, work);
}
void ComplexFftPlan::backward(ConstSplit in, Split out, Split work) const {
  run(true, in, out, work);
}

namespace {
std::size_t bluestein_length(std::size_t n) {
  std::size_t m = 2 * n - 1;
  while (!ComplexFftPlan::supports(m)) ++m;
  return m;
}
}  // namespace

BluesteinFftPlan::BluesteinFftPlan(std::size_t n)
    : n_(n == 0 ? throw std::invalid_argument("BluesteinFftPlan: length 0") : n),
      m_(bluestein_length(n)),
      plan_(m_) {
  chirp_re_.resize(n_);
  chirp_im_.resize(n_);
  for (std::size_t j = 0; j < n_; ++j) {
    // j^2 mod 2n keeps the angle small and exact (e^{-i pi m/n} has period 2n in m).
    const std::size_t r = (j * j) % (2 * n_);
    const double angle = -std::numbers::pi * static_cast<double>(r) / static_cast<double>(n_);
    chirp_re_[j] = std::cos(angle);
    chirp_im_[j] = std::sin(angle);
  }
  for (auto* v : {&kernel_re_, &kernel_im_, &a_re_, &a_im_, &f_re_, &f_im_, &work_re_, &work_im_}) {
    v->assign(m_, 0.0);
  }
  in_im_.resize(n_);
  // b_j = conj(w_j) for 0 <= j < n and b_{m-j} = b_j: the chirp at negative lags.
  for (std::size_t j = 0; j < n_; ++j) {
    a_re_[j] = chirp_re_[j];
    a_im_[j] = -chirp_im_[j];
    if (j > 0) {
      a_re_[m_ - j] = chirp_re_[j];
      a_im_[m_ - j] = -chirp_im_[j];
    }
  }
  plan_.forward({a_re_.data(), a_im_.data()}, {kernel_re_.data(), kernel_im_.data()},
                {work_re_.data(), work_im_.data()});
}

void BluesteinFftPlan::forward(ComplexFftPlan::ConstSplit in, ComplexFftPlan::Split out) {
  std::fill(a_re_.begin() + static_cast<std::ptrdiff_t>(n_), a_re_.end(), 0.0);
  std::fill(a_im_.begin() + static_cast<std::ptrdiff_t>(n_), a_im_.end(), 0.0);
  for (std::size_t j = 0; j < n_; ++j) {
    BT_CMUL(a_re_[j], a_im_[j], in.re[j], in.im[j], chirp_re_[j], chirp_im_[j]);
  }
  plan_.forward({a_re_.data(), a_im_.data()}, {f_re_.data(), f_im_.data()},
                {work_re_.data(), work_im_.data()});
  for (std::size_t k = 0; k < m_; ++k) {
    BT_CMUL(f_re_[k], f_im_[k], f_re_[k], f_im_[k], kernel_re_[k], kernel_im_[k]);
  }
  plan_.backward({f_re_.data(), f_im_.data()}, {a_re_.data(), a_im_.data()},
                 {work_re_.data(), work_im_.data()});
  const double scale = 1.0 / static_cast<double>(m_);
  for (std::size_t k = 0; k < n_; ++k) {
    BT_CMUL(out.re[k], out.im[k], a_re_[k] * scale, a_im_[k] * scale, chirp_re_[k], chirp_im_[k]);
  }
}

// The inverse sum is the conjugate of the forward transform of the conjugate.
void BluesteinFftPlan::backward(ComplexFftPlan::ConstSplit in, ComplexFftPlan::Split out) {
  for (std::size_t j = 0; j < n_; ++j) in_im_[j] = -in.im[j];
  forward({in.re, in_im_.data()}, out);
  for (std::size_t k = 0; k < n_; ++k) out.im[k] = -out.im[k];
}

// LowBinDft kernels, written once for W-wide vectors (GCC/Clang vector extensions) and
// compiled three times by function multiversioning: W = 8 (AVX-512), W = 4 (AVX2 with FMA)
// and W = 4 in baseline x86-64 (two SSE2 registers per vector). FMA contraction is allowed;
// accumulators are sized to stay in registers (8 vectors per loop).
namespace {

// The helpers are always inlined into the kernels, so no vector crosses a call and the ABI
// note GCC gives for wide vectors in the baseline build does not apply (GCC reports it when
// it finalises the file, hence no pop).
#pragma GCC diagnostic ignored "-Wpsabi"
template <int W>
struct Lanes;
template <>
struct Lanes<4> {
  typedef double Vec __attribute__((vector_size(32)));
};
template <>
struct Lanes<8> {
  typedef double Vec __attribute__((vector_size(64)));
};
template <int W>
using Vec = typename Lanes<W>::Vec;

template <int W>
BT_ALWAYS_INLINE Vec<W> load(const double* p) {
  Vec<W> v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <int W>
BT_ALWAYS_INLINE void store(double* p, Vec<W> v) {
  std::memcpy(p, &v, sizeof v);
}
template <int W>
BT_ALWAYS_INLINE Vec<W> splat(double x) {
  Vec<W> v;
  for (int i = 0; i < W; ++i) v[i] = x;
  return v;
}

constexpr std::size_t kBlock = LowBinDft::kBlock;
constexpr std::size_t kStride = LowBinDft::kMaxBins;  // row length of the by-r and block tables

struct LowBinForwardArgs {
  const double* head;
  std::size_t head_n;
  const double* tail;
  std::size_t n, blocks, bins;
  const double *cos_by_r, *sin_by_r, *block_cos, *block_sin;
  double* re;
  double* im;
};

// Bins k0 .. k0 + W V - 1 (the tables are kStride wide, so a chunk may run past `bins`).
template <int W, int V>
BT_ALWAYS_INLINE void low_bin_forward_chunk(const LowBinForwardArgs& a, std::size_t k0) {
  Vec<W> xr[V] = {}, xi[V] = {};
  double local[kBlock];
  for (std::size_t b = 0; b < a.blocks; ++b) {
    const std::size_t j0 = b * kBlock;
    const double* x = a.head + j0;
    if (j0 + kBlock > a.head_n) {  // the block reaches into the tail (or past n: zeros)
      for (std::size_t r = 0; r < kBlock; ++r) {
        const std::size_t j = j0 + r;
        local[r] = j < a.head_n ? a.head[j] : j < a.n ? a.tail[j - a.head_n] : 0.0;
      }
      x = local;
    }
    // s = sum_r x_r e^{-2 pi i r k/n} = sr - i si
    Vec<W> sr[V] = {}, si[V] = {};
    const double* c = a.cos_by_r + k0;
    const double* s = a.sin_by_r + k0;
    for (std::size_t r = 0; r < kBlock; ++r) {
      const Vec<W> v = splat<W>(x[r]);
      for (int i = 0; i < V; ++i) {
        sr[i] += v * load<W>(c + r * kStride + W * i);
        si[i] += v * load<W>(s + r * kStride + W * i);
      }
    }
    // X += e^{-2 pi i b kBlock k/n} s = (wc - i ws)(sr - i si)
    for (int i = 0; i < V; ++i) {
      const Vec<W> wc = load<W>(a.block_cos + b * kStride + k0 + W * i);
      const Vec<W> ws = load<W>(a.block_sin + b * kStride + k0 + W * i);
      xr[i] += wc * sr[i] - ws * si[i];
      xi[i] -= wc * si[i] + ws * sr[i];
    }
  }
  double out_re[W * V], out_im[W * V];
  for (int i = 0; i < V; ++i) {
    store<W>(out_re + W * i, xr[i]);
    store<W>(out_im + W * i, xi[i]);
  }
  for (std::size_t k = k0; k < a.bins && k < k0 + W * V; ++k) {
    a.re[k] = out_re[k - k0];
    a.im[k] = out_im[k - k0];
  }
}

template <int W>
BT_ALWAYS_INLINE void low_bin_forward_impl(const LowBinForwardArgs& a) {
  static_assert(kStride % W == 0);                     // a chunk never reads past a table row
  constexpr std::size_t kMaxVectors = W == 8 ? 4 : 2;  // 4 V accumulators: 16 of 32 / 8 of 16
  for (std::size_t k0 = 0; k0 < a.bins; k0 += kMaxVectors * W) {
    const std::size_t v = std::min<std::size_t>(kMaxVectors, (a.bins - k0 + W - 1) / W);
    if constexpr (kMaxVectors == 4) {
      switch (v) {
        case 1:
          low_bin_forward_chunk<W, 1>(a, k0);
          break;
        case 2:
          low_bin_forward_chunk<W, 2>(a, k0);
          break;
        case 3:
          low_bin_forward_chunk<W, 3>(a, k0);
          break;
        default:
          low_bin_forward_chunk<W, 4>(a, k0);
          break;
      }
    } else {
      v == 1 ? low_bin_forward_chunk<W, 1>(a, k0) : low_bin_forward_chunk<W, 2>(a, k0);
    }
  }
}

struct LowBinInverseArgs {
  const double* re;  // Y_k scaled by c_k / n (c_0 = 1 with Im Y_0 = 0, c_k = 2)
  const double* im;
  std::size_t bins, out_n;
  const double *cos_by_k, *sin_by_k, *block_cos, *block_sin;
  double* y;
  const double* base;
  double* rest;
};

template <int W>
BT_ALWAYS_INLINE void low_bin_inverse_impl(const LowBinInverseArgs& a) {
  constexpr int kVectors = W == 8 ? 8 : 4;     // two sets: 16 of 32 registers / 8 of 16
  constexpr std::size_t kPass = kVectors * W;  // samples per pass over the bins
  static_assert(kBlock % kPass == 0);
  double ar[kStride], ai[kStride];
  double local[kPass];
  for (std::size_t j0 = 0; j0 < a.out_n; j0 += kBlock) {
    const std::size_t b = j0 / kBlock;
    // A_k = Y_k e^{+2 pi i b kBlock k/n}
    for (std::size_t k = 0; k < a.bins; ++k) {
      const double wc = a.block_cos[b * kStride + k], ws = a.block_sin[b * kStride + k];
      ar[k] = a.re[k] * wc - a.im[k] * ws;
      ai[k] = a.re[k] * ws + a.im[k] * wc;
    }
    for (std::size_t h = 0; h < kBlock && j0 + h < a.out_n; h += kPass) {
      // y_r = sum_k Re(A_k e^{+2 pi i r k/n}) = sum_k A_k.re cos - A_k.im sin
      Vec<W> acc_c[kVectors] = {}, acc_s[kVectors] = {};
      for (std::size_t k = 0; k < a.bins; ++k) {
        const Vec<W> c = splat<W>(ar[k]), s = splat<W>(ai[k]);
        const double* ck = a.cos_by_k + k * kBlock + h;
        const double* sk = a.sin_by_k + k * kBlock + h;
        for (int i = 0; i < kVectors; ++i) {
          acc_c[i] += c * load<W>(ck + W * i);
          acc_s[i] += s * load<W>(sk + W * i);
        }
      }
      Vec<W> acc[kVectors];
      for (int i = 0; i < kVectors; ++i) acc[i] = acc_c[i] - acc_s[i];
      const std::size_t j = j0 + h;
      if (j + kPass <= a.out_n) {
        for (int i = 0; i < kVectors; ++i) store<W>(a.y + j + W * i, acc[i]);
        if (a.rest != nullptr) {
          for (int i = 0; i < kVectors; ++i) {
            store<W>(a.rest + j + W * i, load<W>(a.base + j + W * i) - acc[i]);
          }
        }
      } else {
        for (int i = 0; i < kVectors; ++i) store<W>(local + W * i, acc[i]);
        for (std::size_t r = 0; j + r < a.out_n; ++r) {
          a.y[j + r] = local[r];
          if (a.rest != nullptr) a.rest[j + r] = a.base[j + r] - local[r];
        }
      }
    }
  }
}

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define BT_TARGET(isa) __attribute__((target(isa), optimize("fp-contract=fast")))
BT_TARGET("arch=x86-64-v4") void low_bin_forward(const LowBinForwardArgs& a) {
  low_bin_forward_impl<8>(a);
}
BT_TARGET("arch=x86-64-v3") void low_bin_forward(const LowBinForwardArgs& a) {
  low_bin_forward_impl<4>(a);
}
BT_TARGET("default") void low_bin_forward(const LowBinForwardArgs& a) {
  low_bin_forward_impl<4>(a);
}
BT_TARGET("arch=x86-64-v4") void low_bin_inverse(const LowBinInverseArgs& a) {
  low_bin_inverse_impl<8>(a);
}
BT_TARGET("arch=x86-64-v3") void low_bin_inverse(const LowBinInverseArgs& a) {
  low_bin_inverse_impl<4>(a);
}
BT_TARGET("default") void low_bin_inverse(const LowBinInverseArgs& a) {
  low_bin_inverse_impl<4>(a);
}
#else
void low_bin_forward(const LowBinForwardArgs& a) { low_bin_forward_impl<4>(a); }
void low_bin_inverse(const LowBinInverseArgs& a) { low_bin_inverse_impl<4>(a); }
#endif

}  // namespace

LowBinDft::LowBinDft(std::size_t n)
    : n_(n < 2 ? throw std::invalid_argument("LowBinDft: length " + std::to_string(n) +
                                             "; must be at least 2")
               : n),
      max_bins_(std::min(kMaxBins, (n - 1) / 2 + 1)),
      blocks_((n + kBlock - 1) / kBlock) {
  // cos and sin of 2 pi i / n for i = (a b) mod n, exactly reduced.
  auto root = [n](std::size_t a, std::size_t b, double& c, double& s) {
    const std::size_t i = (a % n) * (b % n) % n;
    const double angle = 2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(n);
    c = std::cos(angle);
    s = std::sin(angle);
  };
  cos_by_r_.resize(kBlock * kMaxBins);
  sin_by_r_.resize(kBlock * kMaxBins);
  cos_by_k_.resize(kBlock * kMaxBins);
  sin_by_k_.resize(kBlock * kMaxBins);
  for (std::size_t r = 0; r < kBlock; ++r) {
    for (std::size_t k = 0; k < kMaxBins; ++k) {
      double c, s;
      root(r, k, c, s);
      cos_by_r_[r * kMaxBins + k] = cos_by_k_[k * kBlock + r] = c;
      sin_by_r_[r * kMaxBins + k] = sin_by_k_[k * kBlock + r] = s;
    }
  }
  // One row more than there are blocks: the forward kernel takes blocks in pairs.
  block_cos_.resize((blocks_ + 1) * kMaxBins);
  block_sin_.resize((blocks_ + 1) * kMaxBins);
  for (std::size_t b = 0; b <= blocks_; ++b) {
    for (std::size_t k = 0; k < kMaxBins; ++k) {
      root(b * kBlock, k, block_cos_[b * kMaxBins + k], block_sin_[b * kMaxBins + k]);
    }
  }
}

namespace {
void require_bins(std::size_t bins, std::size_t max_bins, const char* what) {
  if (bins > max_bins) {
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(bins) +
                                " bins; this length allows at most " + std::to_string(max_bins));
  }
}
}  // namespace

void LowBinDft::forward(std::span<const double> head, std::span<const double> tail,
                        std::size_t bins, double* re, double* im) const {
  require_bins(bins, max_bins_, "LowBinDft::forward");
  if (head.size() + tail.size() != n_) {
    throw std::invalid_argument("LowBinDft::forward: " + std::to_string(head.size()) + " + " +
                                std::to_string(tail.size()) + " samples for a plan of " +
                                std::to_string(n_));
  }
  low_bin_forward({head.data(), head.size(), tail.data(), n_, blocks_, bins, cos_by_r_.data(),
                   sin_by_r_.data(), block_cos_.data(), block_sin_.data(), re, im});
}

void LowBinDft::inverse(const double* re, const double* im, std::size_t bins, std::span<double> y,
                        const double* base, double* rest) const {
  require_bins(bins, max_bins_, "LowBinDft::inverse");
  if (y.size() > n_) {
    throw std::invalid_argument("LowBinDft::inverse: " + std::to_string(y.size()) +
                                " samples from a plan of " + std::to_string(n_));
  }
  double sre[kMaxBins], sim[kMaxBins];
  const double scale = 1.0 / static_cast<double>(n_);
  for (std::size_t k = 0; k < bins; ++k) {
    const double c = k == 0 ? scale : 2.0 * scale;
    sre[k] = c * re[k];
    sim[k] = k == 0 ? 0.0 : c * im[k];
  }
  low_bin_inverse({sre, sim, bins, y.size(), cos_by_k_.data(), sin_by_k_.data(), block_cos_.data(),
                   block_sin_.data(), y.data(), base, rest});
}

bool RealFftPlan::supports(std::size_t n) {
  return n >= 2 && n % 2 == 0 && ComplexFftPlan::supports(n / 2);
}

namespace {
std::size_t checked_half(std::size_t n) {
  if (!RealFftPlan::supports(n)) {
    throw std::invalid_argument("RealFftPlan: length " + std::to_string(n) +
                                " is not even with n/2 free of prime factors above 5");
  }
  return n / 2;
}
}  // namespace

RealFftPlan::RealFftPlan(std::size_t n) : n_(n), half_(checked_half(n)) {
  const std::size_t h = n / 2;
  rotation_re_.resize(h);
  rotation_im_.resize(h);
  for (std::size_t k = 0; k < h; ++k) {
    const double angle = -2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(n);
    rotation_re_[k] = std::cos(angle);
    rotation_im_[k] = std::sin(angle);
  }
  for (auto* v : {&z_re_, &z_im_, &out_re_, &out_im_, &work_re_, &work_im_}) v->resize(h);
}

// z_j = x_{2j} + i x_{2j+1} has Z = E + i O (E, O the spectra of the even and odd samples),
// and X_k = E_k + e^{-2 pi i k/n} O_k with E_k = (Z_k + conj Z_{h-k})/2,
// O_k = (Z_k - conj Z_{h-k})/(2i).
void RealFftPlan::forward(std::span<const double> x, std::vector<cd>& spectrum) {
  if (x.size() != n_) {
    throw std::invalid_argument("RealFftPlan::forward: " + std::to_string(x.size()) +
                                " samples for a plan of " + std::to_string(n_));
  }
  const std::size_t h = n_ / 2;
  for (std::size_t j = 0; j < h; ++j) {
    z_re_[j] = x[2 * j];
    z_im_[j] = x[2 * j + 1];
  }
  half_.forward({z_re_.data(), z_im_.data()}, {out_re_.data(), out_im_.data()},
                {work_re_.data(), work_im_.data()});
  spectrum.resize(h + 1);
  // std::complex<double> is laid out as double[2] ([complex.numbers.general]).
  real_forward_post(out_re_.data(), out_im_.data(), rotation_re_.data(), rotation_im_.data(), h,
                    reinterpret_cast<double*>(spectrum.data()));
}

// The reverse: E_k = (X_k + conj X_{h-k})/2, O_k = (X_k - conj X_{h-k}) e^{+2 pi i k/n}/2,
// Z_k = E_k + i O_k, and z = IDFT_h(Z) / h.
void RealFftPlan::inverse(std::span<const cd> spectrum, std::span<double> x) {
  const std::size_t h = n_ / 2;
  if (spectrum.size() != h + 1 || x.size() != n_) {
    throw std::invalid_argument("RealFftPlan::inverse: " + std::to_string(spectrum.size()) +
                                " bins and " + std::to_string(x.size()) +
                                " samples for a plan of " + std::to_string(n_));
  }
  real_inverse_pre(reinterpret_cast<const double*>(spectrum.data()), rotation_re_.data(),
                   rotation_im_.data(), h, z_re_.data(), z_im_.data());
  half_.backward({z_re_.data(), z_im_.data()}, {out_re_.data(), out_im_.data()},
                 {work_re_.data(), work_im_.data()});
  const double scale = 1.0 / static_cast<double>(h);
  for (std::size_t j = 0; j < h; ++j) {
    x[2 * j] = out_re_[j] * scale;
    x[2 * j + 1] = out_im_[j] * scale;
  }
}

}  // namespace basintwin::analysis::detail
