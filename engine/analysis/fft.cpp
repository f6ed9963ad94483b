#include "engine/analysis/fft.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace basintwin::analysis::detail {

namespace {

using cd = std::complex<double>;

// Plain complex arithmetic: std::complex's operator* guards against infinities with a slow
// path that also keeps the compiler from vectorising the butterflies.
inline cd mul(cd a, cd b) {
  return {a.real() * b.real() - a.imag() * b.imag(), a.real() * b.imag() + a.imag() * b.real()};
}
// a * (-i) for the forward transform, a * (+i) for the inverse.
template <bool Inverse>
inline cd rot(cd a) {
  return Inverse ? cd{-a.imag(), a.real()} : cd{a.imag(), -a.real()};
}
template <bool Inverse>
inline cd tw(cd w) {
  return Inverse ? std::conj(w) : w;
}

// One decimation-in-frequency Stockham stage of radix p: for each of the s interleaved
// sub-transforms t of length n = p m, element q at x[t + s q],
//   y[t + s (p q + r)] = w^{q r} sum_{r'} x[t + s (q + r' m)] e^{-2 pi i r r'/p},  w = e^{-2 pi i/n},
// which leaves p s interleaved sub-transforms of length m and, after the last stage, the
// spectrum in natural order.
template <bool Inverse>
void radix2(std::size_t m, std::size_t s, const cd* w, const cd* x, cd* y) {
  for (std::size_t q = 0; q < m; ++q) {
    const cd w1 = tw<Inverse>(w[q]);
    const cd* a = x + s * q;
    cd* b = y + s * 2 * q;
    for (std::size_t t = 0; t < s; ++t) {
      const cd a0 = a[t], a1 = a[t + s * m];
      b[t] = a0 + a1;
      b[t + s] = mul(a0 - a1, w1);
    }
  }
}

template <bool Inverse>
void radix3(std::size_t m, std::size_t s, const cd* w, const cd* x, cd* y) {
  constexpr double kSin = 0.86602540378443864676;  // sin(2 pi / 3)
  for (std::size_t q = 0; q < m; ++q) {
    const cd w1 = tw<Inverse>(w[2 * q]), w2 = tw<Inverse>(w[2 * q + 1]);
    const cd* a = x + s * q;
    cd* b = y + s * 3 * q;
    for (std::size_t t = 0; t < s; ++t) {
      const cd a0 = a[t], a1 = a[t + s * m], a2 = a[t + 2 * s * m];
      const cd sum = a1 + a2;
      const cd mid = a0 - 0.5 * sum;
      const cd d = kSin * rot<Inverse>(a1 - a2);
      b[t] = a0 + sum;
      b[t + s] = mul(mid + d, w1);
      b[t + 2 * s] = mul(mid - d, w2);
    }
  }
}

template <bool Inverse>
void radix4(std::size_t m, std::size_t s, const cd* w, const cd* x, cd* y) {
  for (std::size_t q = 0; q < m; ++q) {
    const cd w1 = tw<Inverse>(w[3 * q]), w2 = tw<Inverse>(w[3 * q + 1]),
             w3 = tw<Inverse>(w[3 * q + 2]);
    const cd* a = x + s * q;
    cd* b = y + s * 4 * q;
    for (std::size_t t = 0; t < s; ++t) {
      const cd a0 = a[t], a1 = a[t + s * m], a2 = a[t + 2 * s * m], a3 = a[t + 3 * s * m];
      const cd b0 = a0 + a2, b1 = a0 - a2, b2 = a1 + a3, b3 = rot<Inverse>(a1 - a3);
      b[t] = b0 + b2;
      b[t + s] = mul(b1 + b3, w1);
      b[t + 2 * s] = mul(b0 - b2, w2);
      b[t + 3 * s] = mul(b1 - b3, w3);
    }
  }
}

template <bool Inverse>
void radix5(std::size_t m, std::size_t s, const cd* w, const cd* x, cd* y) {
  constexpr double kC1 = 0.30901699437494742410;   // cos(2 pi / 5)
  constexpr double kC2 = -0.80901699437494742410;  // cos(4 pi / 5)
  constexpr double kS1 = 0.95105651629515357212;   // sin(2 pi / 5)
  constexpr double kS2 = 0.58778525229247312917;   // sin(4 pi / 5)
  for (std::size_t q = 0; q < m; ++q) {
    const cd w1 = tw<Inverse>(w[4 * q]), w2 = tw<Inverse>(w[4 * q + 1]),
             w3 = tw<Inverse>(w[4 * q + 2]), w4 = tw<Inverse>(w[4 * q + 3]);
    const cd* a = x + s * q;
    cd* b = y + s * 5 * q;
    for (std::size_t t = 0; t < s; ++t) {
      const cd a0 = a[t], a1 = a[t + s * m], a2 = a[t + 2 * s * m], a3 = a[t + 3 * s * m],
               a4 = a[t + 4 * s * m];
      const cd t1 = a1 + a4, t2 = a2 + a3, t3 = a1 - a4, t4 = a2 - a3;
      const cd c1 = a0 + kC1 * t1 + kC2 * t2;
      const cd c2 = a0 + kC2 * t1 + kC1 * t2;
      const cd d1 = rot<Inverse>(kS1 * t3 + kS2 * t4);
      const cd d2 = rot<Inverse>(kS2 * t3 - kS1 * t4);
      b[t] = a0 + t1 + t2;
      b[t + s] = mul(c1 + d1, w1);
      b[t + 2 * s] = mul(c2 + d2, w2);
      b[t + 3 * s] = mul(c2 - d2, w3);
      b[t + 4 * s] = mul(c1 - d1, w4);
    }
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
    Stage stage{p, rest / static_cast<std::size_t>(p), s, {}};
    stage.twiddle.resize(stage.m * static_cast<std::size_t>(p - 1));
    for (std::size_t q = 0; q < stage.m; ++q) {
      for (int r = 1; r < p; ++r) {
        // Reduce q r modulo the stage length first so that the angle stays accurate.
        const std::size_t k = (q * static_cast<std::size_t>(r)) % rest;
        const double angle = -2.0 * std::numbers::pi * static_cast<double>(k) /
                             static_cast<double>(rest);
        stage.twiddle[q * static_cast<std::size_t>(p - 1) + static_cast<std::size_t>(r - 1)] =
            {std::cos(angle), std::sin(angle)};
      }
    }
    stages_.push_back(std::move(stage));
    rest /= static_cast<std::size_t>(p);
    s *= static_cast<std::size_t>(p);
  }
}

template <bool Inverse>
void ComplexFftPlan::run(const cd* in, cd* out, cd* work) const {
  if (stages_.empty()) {
    out[0] = in[0];
    return;
  }
  // Ping-pong between out and work so that the last stage writes out.
  const cd* src = in;
  cd* dst = stages_.size() % 2 == 1 ? out : work;
  for (const Stage& st : stages_) {
    const cd* w = st.twiddle.data();
    switch (st.radix) {
      case 2: radix2<Inverse>(st.m, st.s, w, src, dst); break;
      case 3: radix3<Inverse>(st.m, st.s, w, src, dst); break;
      case 4: radix4<Inverse>(st.m, st.s, w, src, dst); break;
      default: radix5<Inverse>(st.m, st.s, w, src, dst); break;
    }
    src = dst;
    dst = dst == out ? work : out;
  }
}

void ComplexFftPlan::forward(const cd* in, cd* out, cd* work) const { run<false>(in, out, work); }
void ComplexFftPlan::backward(const cd* in, cd* out, cd* work) const { run<true>(in, out, work); }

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
  rotation_.resize(h);
  for (std::size_t k = 0; k < h; ++k) {
    const double angle = -2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(n);
    rotation_[k] = {std::cos(angle), std::sin(angle)};
  }
  z_.resize(h);
  out_.resize(h);
  work_.resize(h);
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
  for (std::size_t j = 0; j < h; ++j) z_[j] = {x[2 * j], x[2 * j + 1]};
  half_.forward(z_.data(), out_.data(), work_.data());
  spectrum.resize(h + 1);
  const cd z0 = out_[0];
  spectrum[0] = {z0.real() + z0.imag(), 0.0};
  spectrum[h] = {z0.real() - z0.imag(), 0.0};
  for (std::size_t k = 1; k < h; ++k) {
    const cd a = out_[k], b = std::conj(out_[h - k]);
    const cd e = 0.5 * (a + b);
    const cd d = 0.5 * (a - b);
    const cd o{d.imag(), -d.real()};  // d / i
    spectrum[k] = e + mul(rotation_[k], o);
  }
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
  {
    const double x0 = spectrum[0].real(), xh = spectrum[h].real();
    z_[0] = {0.5 * (x0 + xh), 0.5 * (x0 - xh)};
  }
  for (std::size_t k = 1; k < h; ++k) {
    const cd a = spectrum[k], b = std::conj(spectrum[h - k]);
    const cd e = 0.5 * (a + b);
    const cd o = mul(0.5 * (a - b), std::conj(rotation_[k]));
    z_[k] = {e.real() - o.imag(), e.imag() + o.real()};  // e + i o
  }
  half_.backward(z_.data(), out_.data(), work_.data());
  const double scale = 1.0 / static_cast<double>(h);
  for (std::size_t j = 0; j < h; ++j) {
    x[2 * j] = out_[j].real() * scale;
    x[2 * j + 1] = out_[j].imag() * scale;
  }
}

}  // namespace basintwin::analysis::detail
