#include "engine/waves/wave_field.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "engine/waves/dispersion.hpp"
#include "engine/waves/interrupt.hpp"
#include "engine/waves/large_table.hpp"
#include "engine/waves/pair_table.hpp"
#include "engine/waves/simd_kernels.hpp"
#include "engine/waves/sincos.hpp"
#include "engine/waves/validation.hpp"
#include "engine/waves/wavemaker.hpp"

namespace basintwin::waves {
namespace {

using Complex = std::complex<double>;
constexpr Complex kI(0.0, 1.0);
// Rotating phasors accumulate ~1 ulp of phase per step; re-anchor them to exact values this
// often so that long series stay at round-off.
constexpr std::size_t kResyncInterval = 1024;

// Real part of sum_j x_j w_j.
double real_dot(const std::vector<Complex>& x, const std::vector<Complex>& w) {
  double s = 0.0;
  for (std::size_t j = 0; j < x.size(); ++j)
    s += x[j].real() * w[j].real() - x[j].imag() * w[j].imag();
  return s;
}

// Series Re sum_j b_j e^{-i 2 pi j df (t0 + i dt)} for i < n, O(nonzero bins) per sample.
std::vector<double> bin_series(const std::vector<Complex>& bins, double df, double t0, double dt,
                               std::size_t n) {
  std::vector<int> index;
  for (std::size_t j = 0; j < bins.size(); ++j) {
    if (bins[j] != Complex(0.0, 0.0)) index.push_back(static_cast<int>(j));
  }
  std::vector<Complex> c(index.size()), r(index.size());
  for (std::size_t q = 0; q < index.size(); ++q) {
    r[q] = std::polar(1.0, -2.0 * std::numbers::pi * df * index[q] * dt);
  }
  std::vector<double> out(n, 0.0);
  if (detail::simd_kernels_available()) {
    // The same recurrence in lanes (simd_kernels.hpp), re-anchored as below.
    const std::size_t m = (index.size() + 3) / 4 * 4;
    std::vector<double> cr(m, 0.0), ci(m, 0.0), rr(m, 0.0), ri(m, 0.0);
    for (std::size_t q = 0; q < index.size(); ++q) {
      rr[q] = r[q].real();
      ri[q] = r[q].imag();
    }
    for (std::size_t i0 = 0; i0 < n; i0 += kResyncInterval) {
      const double t = t0 + static_cast<double>(i0) * dt;
      for (std::size_t q = 0; q < index.size(); ++q) {
        const Complex cq =
            bins[index[q]] * std::polar(1.0, -2.0 * std::numbers::pi * df * index[q] * t);
        cr[q] = cq.real();
        ci[q] = cq.imag();
      }
      poll_interrupt();
      detail::rotate_and_sum(cr.data(), ci.data(), rr.data(), ri.data(), m,
                             std::min(kResyncInterval, n - i0), out.data() + i0);
    }
    return out;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (i % kResyncInterval == 0) {
      const double t = t0 + static_cast<double>(i) * dt;
      for (std::size_t q = 0; q < index.size(); ++q) {
        c[q] = bins[index[q]] * std::polar(1.0, -2.0 * std::numbers::pi * df * index[q] * t);
      }
    }
    if (i % kResyncInterval == 0) poll_interrupt();
    double s = 0.0;
    for (std::size_t q = 0; q < index.size(); ++q) {
      s += c[q].real();
      c[q] *= r[q];
    }
    out[i] = s;
  }
  return out;
}

}  // namespace

void WaveModelOptions::validate() const {
  detail::require_range("water_density [kg/m^3]", water_density, 0.0, 2000.0, true, false);
  detail::require_positive("gravity [m/s^2]", gravity);
  detail::require_range("anchor_radius [m]", anchor_radius, 0.0, 1e6, false, false);
}

// Second-order (and free-wave) complex amplitudes per frequency bin at one point.
struct WaveField::PointBins {
  std::vector<Complex> eta;
  std::vector<Complex> phi, u, v, w;  // potential and velocity at the point's depth
  // With kinematics, the same amplitudes laid out for detail::second_order_sums: in blocks of
  // four bins, per bin the real parts of (u, v, w, eta) and their imaginary parts, then the
  // block's real and imaginary parts of phi (zero padding).
  std::vector<double> lanes;
  bool kinematics = false;
  double z = 0.0;
};

// The pair table and, for the per-point pair sums, the (frequency, direction) grid of the
// components: at a point the components of one grid cell add up to one complex amplitude
// Z[d][f], and the pair sums become, for every frequency fa and direction pair (da, db), an
// element-wise update over the higher frequencies fb (vectorisable) of per-entry sums
//   S0 = sum Z_a Z_b, SX = sum (k_xa + k_xb) Z_a Z_b, SY (sum);  D0 = sum Z_b conj(Z_a), DX, DY
// (difference), the kernel and depth factors of the entry (fa, fb, |da - db|) being applied
// once per entry instead of once per pair. Exact (the same sums in another order).
struct WaveField::PairTable {
  explicit PairTable(detail::PairTable t) : table(std::move(t)) {}
  detail::PairTable table;
  bool use_grid = false;  // false when the grid is sparse (then the pair loop is direct)
  int nf = 0, nd = 0, nq = 0;
  std::vector<int> cell;         // per component: d * nf + f
  std::vector<double> gkx, gky;  // per cell (d * nf + f): wave vector
  std::vector<int> ubin;         // per frequency index
  // Per entry: |K| and the point-independent parts of its depth profiles (e^{-2Kh} and
  // 1 / (1 + e^{-2Kh})), for the sum and the difference term.
  struct Depth {
    double k = 0.0, e2 = 1.0, inv = 0.5;
  };
  std::vector<Depth, detail::LargeTableAllocator<Depth>> dsum, ddiff;
  // For detail::pair_sums_row (CPUs with the SIMD kernels, grid only): the ordered direction
  // pairs of each delta q (pair_first[q] .. pair_first[q + 1]), and per frequency fa the
  // coefficients of its entries (fa, fb > fa, q) in rows of lp(fa) = the n = nf - fa - 1
  // higher frequencies rounded up to four, from coef_first[fa] (detail::kPairCoefs rows per q).
  // The table is kept when it takes at most kMaxCoefBytes (F14s: 10 MB); a larger one (a
  // long-crested sea of thousands of frequencies) would double the kernel table's memory, and
  // its rows are then written per frequency fa as each point needs them (coef empty).
  static constexpr std::size_t kMaxCoefBytes = std::size_t{64} << 20;
  std::vector<int> pair_da, pair_db, pair_first;
  std::vector<double, detail::LargeTableAllocator<double>> coef;
  std::vector<std::size_t> coef_first;
  static std::size_t padded(std::size_t n) { return (n + 3) / 4 * 4; }
  // Writes the rows of frequency fa (nq * kPairCoefs * padded(nf - fa - 1) doubles) into c.
  void coef_rows(int fa, double* c) const;
};

void WaveField::PairTable::coef_rows(int fa, double* out) const {
  constexpr std::size_t kCoefs = detail::kPairCoefs;
  const std::size_t lp = padded(static_cast<std::size_t>(nf - fa - 1));
  for (int q = 0; q < nq; ++q) {
    double* c = out + static_cast<std::size_t>(q) * kCoefs * lp;
    for (int fb = fa + 1; fb < nf; ++fb) {
      const std::size_t j = static_cast<std::size_t>(fb - fa - 1);
      const int e = table.pair_entry(fa, fb, q);
      const BoundPairKernel& kern = table.entry(static_cast<std::size_t>(e));
      const SecondOrderTerm* terms[2] = {&kern.sum, &kern.difference};
      const Depth* depths[2] = {&dsum[e], &ddiff[e]};
      for (int t = 0; t < 2; ++t) {
        const double values[7] = {terms[t]->eta.real(),
                                  terms[t]->eta.imag(),
                                  terms[t]->potential.real(),
                                  terms[t]->potential.imag(),
                                  depths[t]->k,
                                  depths[t]->e2,
                                  depths[t]->inv};
        for (int v = 0; v < 7; ++v) c[(7 * t + v) * lp + j] = values[v];
      }
    }
    for (std::size_t j = static_cast<std::size_t>(nf - fa - 1); j < lp; ++j) {
      for (std::size_t r = 0; r < kCoefs; ++r) c[r * lp + j] = 0.0;
      c[5 * lp + j] = c[12 * lp + j] = 1.0;  // padding: e^{-2Kh} of K = 0
      c[6 * lp + j] = c[13 * lp + j] = 0.5;
    }
  }
}

namespace {

// Complex product without the NaN/Inf recovery of operator* (all operands are finite here).
inline Complex mul(const Complex& a, const Complex& b) {
  return Complex(a.real() * b.real() - a.imag() * b.imag(),
                 a.real() * b.imag() + a.imag() * b.real());
}

// cosh(k (z + h)) / cosh(k h) and k sinh(k (z + h)) / cosh(k h) from the precomputed parts.
inline void depth_factors(double k, double e2h, double inv, double z, double depth, double* fc,
                          double* fs) {
  const double e1 = std::exp(k * z);
  if (!(e1 > 0.0)) {
    *fc = detail::cosh_profile(k, z, depth);
    *fs = k * detail::sinh_profile(k, z, depth);
    return;
  }
  const double e2 = e2h / e1;
  *fc = (e1 + e2) * inv;
  *fs = k * (e1 - e2) * inv;
}

// One direction pair (da at frequency fa, db at every fb in [fb0, nf)): accumulate the sum and
// difference products into the per-(delta, fb) sums. acc points at 12 rows of length nf:
// S0 re/im, D0 re/im, then (kinematics) SX, SY, DX, DY re/im.
template <bool kKinematics>
[[gnu::always_inline]] inline void accumulate_row(
    double ar, double ai, double kxa, double kya, const double* __restrict zr,
    const double* __restrict zi, const double* __restrict kx, const double* __restrict ky, int fb0,
    int nf, double* __restrict s0r, double* __restrict s0i, double* __restrict d0r,
    double* __restrict d0i, double* __restrict sxr, double* __restrict sxi, double* __restrict syr,
    double* __restrict syi, double* __restrict dxr, double* __restrict dxi, double* __restrict dyr,
    double* __restrict dyi) {
  for (int fb = fb0; fb < nf; ++fb) {
    const double br = zr[fb], bi = zi[fb];
    const double sr = ar * br - ai * bi, si = ar * bi + ai * br;  // Z_a Z_b
    const double dr = br * ar + bi * ai, di = bi * ar - br * ai;  // Z_b conj(Z_a)
    s0r[fb] += sr;
    s0i[fb] += si;
    d0r[fb] += dr;
    d0i[fb] += di;
    if constexpr (kKinematics) {
      const double kxs = kxa + kx[fb], kys = kya + ky[fb];
      const double kxd = kx[fb] - kxa, kyd = ky[fb] - kya;
      sxr[fb] += kxs * sr;
      sxi[fb] += kxs * si;
      syr[fb] += kys * sr;
      syi[fb] += kys * si;
      dxr[fb] += kxd * dr;
      dxi[fb] += kxd * di;
      dyr[fb] += kyd * dr;
      dyi[fb] += kyd * di;
    }
  }
}

// The hot loop of the per-point precomputation, also compiled for AVX2 where the platform
// selects a clone at load time (GCC/Clang on x86-64 Linux); the result is the same sums.
#if defined(__x86_64__) && defined(__linux__) && (defined(__GNUC__) || defined(__clang__))
#define BASINTWIN_WAVES_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define BASINTWIN_WAVES_CLONES
#endif

#define BASINTWIN_ROW_PARAMS                                                                      \
  double ar, double ai, double kxa, double kya, const double *zr, const double *zi,               \
      const double *kx, const double *ky, int fb0, int nf, double *s0r, double *s0i, double *d0r, \
      double *d0i, double *sxr, double *sxi, double *syr, double *syi, double *dxr, double *dxi,  \
      double *dyr, double *dyi
#define BASINTWIN_ROW_ARGS                                                                     \
  ar, ai, kxa, kya, zr, zi, kx, ky, fb0, nf, s0r, s0i, d0r, d0i, sxr, sxi, syr, syi, dxr, dxi, \
      dyr, dyi

BASINTWIN_WAVES_CLONES void accumulate_row_elevation(BASINTWIN_ROW_PARAMS) {
  accumulate_row<false>(BASINTWIN_ROW_ARGS);
}
BASINTWIN_WAVES_CLONES void accumulate_row_kinematics(BASINTWIN_ROW_PARAMS) {
  accumulate_row<true>(BASINTWIN_ROW_ARGS);
}
#undef BASINTWIN_ROW_PARAMS
#undef BASINTWIN_ROW_ARGS
#undef BASINTWIN_WAVES_CLONES

}  // namespace

WaveField::WaveField(std::vector<LinearComponent> components, const Basin& basin,
                     const WaveModelOptions& options)
    : components_(std::move(components)), basin_(basin), options_(options) {
  basin_.validate();
  options_.validate();
  if (components_.empty()) {
    throw std::invalid_argument("components: the wave field needs at least one component");
  }
  const double g = options_.gravity;
  for (std::size_t n = 0; n < components_.size(); ++n) {
    const auto& c = components_[n];
    const std::string name = "components[" + std::to_string(n) + "]";
    detail::require_positive(name + ".omega [rad/s]", c.omega);
    detail::require_positive(name + ".k [rad/m]", c.k);
    detail::require_range(name + ".amplitude [m]", c.amplitude, 0.0, 1e3, false, false);
    detail::require_finite(name + ".direction [rad]", c.direction);
    detail::require_finite(name + ".phase [rad]", c.phase);
    const double residual = c.omega * c.omega - g * c.k * std::tanh(c.k * basin_.depth);
    if (std::abs(residual) > 1e-8 * c.omega * c.omega) {
      detail::fail(name + ".k [rad/m]", c.k,
                   "it must satisfy omega^2 = g k tanh(k h) for h = " +
                       std::to_string(basin_.depth) + " m (use wave_number(omega, depth))");
    }
    if (options_.generation != Generation::kIdeal && !(std::cos(c.direction) > 1e-6)) {
      detail::fail(name + ".direction [rad]", c.direction,
                   "a flap wavemaker (generation flap or flap2) needs |direction| < pi/2");
    }
  }
  std::stable_sort(
      components_.begin(), components_.end(),
      [](const LinearComponent& a, const LinearComponent& b) { return a.omega < b.omega; });
  const detail::FrequencyGrid grid = detail::frequency_grid(components_);
  df_ = grid.df_hz;
  bin_ = grid.bins;
  max_bin_ = grid.max_bin;
  for (std::size_t n = 0; n < components_.size(); ++n) {
    const auto& c = components_[n];
    amp_.push_back(std::polar(c.amplitude, c.phase));
    kx_.push_back(c.k * std::cos(c.direction));
    ky_.push_back(c.k * std::sin(c.direction));
    if (unique_bin_.empty() || unique_bin_.back() != bin_[n]) {
      unique_bin_.push_back(bin_[n]);
      unique_omega_.push_back(c.omega);
      unique_k_.push_back(c.k);
      unique_depth_factor_.push_back(1.0 / (1.0 + std::exp(-2.0 * c.k * basin_.depth)));
    }
    if (freq_first_.size() < unique_bin_.size()) freq_first_.push_back(n);
    abs_amp_.push_back(c.amplitude);
    phase_.push_back(c.phase);
    omega_bin_.push_back(2.0 * std::numbers::pi * df_ * bin_[n]);
    gkx_over_omega_.push_back(g * kx_.back() / c.omega);
    gky_over_omega_.push_back(g * ky_.back() / c.omega);
    gk_over_omega_.push_back(g * c.k / c.omega);
    k_.push_back(c.k);
  }
  freq_first_.push_back(components_.size());
  {
    // The (direction, frequency) grid of the first-order kernel, when it takes every
    // frequency's components in their order: direction indices by first appearance, strictly
    // increasing within each frequency, and not much sparser than the components.
    std::vector<double> dirs;
    std::vector<std::size_t> dir(components_.size());
    bool ordered = true;
    for (std::size_t f = 0; f + 1 < freq_first_.size() && ordered; ++f) {
      for (std::size_t n = freq_first_[f]; n < freq_first_[f + 1]; ++n) {
        const auto it = std::find(dirs.begin(), dirs.end(), components_[n].direction);
        dir[n] = static_cast<std::size_t>(it - dirs.begin());
        if (it == dirs.end()) dirs.push_back(components_[n].direction);
        if (n > freq_first_[f] && dir[n] <= dir[n - 1]) ordered = false;
      }
    }
    const std::size_t nf = unique_k_.size(), nd = dirs.size();
    const std::size_t nfp = (nf + 3) / 4 * 4;
    if (ordered && nd * nfp <= 2 * components_.size() + 64) {
      first_nd_ = nd;
      first_nf_ = nfp;
      const std::size_t cells = nd * nfp;
      first_cells_.assign(7 * cells, 0.0);
      for (std::size_t f = 0; f < nf; ++f) {
        for (std::size_t n = freq_first_[f]; n < freq_first_[f + 1]; ++n) {
          const std::size_t c = dir[n] * nfp + f;
          const double values[7] = {kx_[n],
                                    ky_[n],
                                    phase_[n],
                                    omega_bin_[n],
                                    abs_amp_[n],
                                    abs_amp_[n] * kx_[n],
                                    abs_amp_[n] * ky_[n]};
          for (int q = 0; q < 7; ++q) first_cells_[q * cells + c] = values[q];
          for (int q = 0; q < 4; ++q) first_max_[q] = std::max(first_max_[q], std::abs(values[q]));
        }
      }
      first_k_.assign(nfp, 0.0);
      first_depth_factor_.assign(nfp, 0.0);
      first_e2kh_.assign(nfp, 0.0);
      first_g_over_omega_.assign(nfp, 0.0);
      for (std::size_t f = 0; f < nf; ++f) {
        first_k_[f] = unique_k_[f];
        first_depth_factor_[f] = unique_depth_factor_[f];
        first_e2kh_[f] = std::exp(-2.0 * unique_k_[f] * basin_.depth);
        first_g_over_omega_[f] = g / unique_omega_[f];
      }
    }
  }
  if (options_.second_order) {
    pairs_ = std::make_unique<PairTable>(detail::PairTable(components_, bin_, basin_.depth, g));
    PairTable& pt = *pairs_;
    const detail::PairTable& table = pt.table;
    pt.nf = table.n_frequencies();
    pt.nd = table.n_directions();
    pt.nq = table.n_deltas();
    const std::size_t n_cells = static_cast<std::size_t>(pt.nf) * pt.nd;
    // A dense grid costs (nf nd)^2 / 2 pair products per point: use it unless it is much larger
    // than the components (e.g. every component with its own direction).
    pt.use_grid = n_cells <= 2 * components_.size() + 16;
    pt.gkx.assign(n_cells, 0.0);
    pt.gky.assign(n_cells, 0.0);
    pt.ubin.assign(pt.nf, 0);
    for (std::size_t n = 0; n < components_.size(); ++n) {
      const int f = table.frequency_index(static_cast<int>(n));
      const int c = table.direction_index(static_cast<int>(n)) * pt.nf + f;
      pt.cell.push_back(c);
      pt.gkx[c] = kx_[n];
      pt.gky[c] = ky_[n];
      pt.ubin[f] = bin_[n];
    }
    const double h = basin_.depth;
    auto depth_parts = [h](double k) {
      const double e = std::exp(-2.0 * k * h);
      return PairTable::Depth{k, e, 1.0 / (1.0 + e)};
    };
    pt.dsum.reserve(table.n_entries());
    pt.ddiff.reserve(table.n_entries());
    for (std::size_t e = 0; e < table.n_entries(); ++e) {
      pt.dsum.push_back(depth_parts(table.entry(e).sum.wave_number));
      pt.ddiff.push_back(depth_parts(table.entry(e).difference.wave_number));
    }
    if (pt.use_grid && detail::cpu_has_simd_kernels()) {
      pt.pair_first.push_back(0);
      for (int q = 0; q < pt.nq; ++q) {
        for (int da = 0; da < pt.nd; ++da) {
          for (int db = 0; db < pt.nd; ++db) {
            if (table.delta_index(da, db) != q) continue;
            pt.pair_da.push_back(da);
            pt.pair_db.push_back(db);
          }
        }
        pt.pair_first.push_back(static_cast<int>(pt.pair_da.size()));
      }
      constexpr std::size_t kCoefs = detail::kPairCoefs;
      std::size_t total = 0;
      for (int fa = 0; fa < pt.nf; ++fa) {
        pt.coef_first.push_back(total);
        total += static_cast<std::size_t>(pt.nq) * kCoefs *
                 PairTable::padded(static_cast<std::size_t>(pt.nf - fa - 1));
      }
      if (total * sizeof(double) <= PairTable::kMaxCoefBytes && detail::pair_coef_table_allowed()) {
        pt.coef.assign(total, 0.0);
        for (int fa = 0; fa + 1 < pt.nf; ++fa) pt.coef_rows(fa, pt.coef.data() + pt.coef_first[fa]);
      }
    }
    if (options_.generation != Generation::kIdeal) {
      free_waves_ = detail::spurious_free_waves(components_, grid, pairs_->table, basin_, g);
      for (const auto& f : free_waves_) {
        free_bin_.push_back(
            static_cast<int>(std::llround(f.omega / (2.0 * std::numbers::pi * df_))));
        free_kx_.push_back(f.k * std::cos(f.direction));
        free_ky_.push_back(f.k * std::sin(f.direction));
        free_g_over_omega_.push_back(g / f.omega);
      }
      free_in_field_ = options_.generation == Generation::kFlap;
    }
  }
}

WaveField::~WaveField() = default;

template <bool kKinematics>
void WaveField::grid_pair_sums(const std::vector<std::complex<double>>& zc, double z,
                               PointBins* bins) const {
  const PairTable& pt = *pairs_;
  const detail::PairTable& table = pt.table;
  const int nf = pt.nf, nd = pt.nd, nq = pt.nq;
  const double h = basin_.depth;
  thread_local std::vector<double> zr, zi, acc;
  zr.assign(static_cast<std::size_t>(nf) * nd, 0.0);
  zi.assign(zr.size(), 0.0);
  for (std::size_t n = 0; n < zc.size(); ++n) {
    zr[pt.cell[n]] += zc[n].real();
    zi[pt.cell[n]] += zc[n].imag();
  }
  constexpr int kRows = kKinematics ? 12 : 4;
  const std::size_t row = static_cast<std::size_t>(nf);
  const bool simd_rows = !pt.pair_first.empty() && detail::simd_kernels_available();
  // The cells again for detail::pair_sums_row: rows padded with zeros (loads of four
  // frequencies past the last).
  thread_local std::vector<double> pzr, pzi, pkx, pky, row_out, row_coef;
  const std::size_t prow = row + 4;
  if (simd_rows) {
    pzr.assign(prow * nd, 0.0);
    pzi.assign(prow * nd, 0.0);
    pkx.assign(prow * nd, 0.0);
    pky.assign(prow * nd, 0.0);
    for (int d = 0; d < nd; ++d) {
      for (int f = 0; f < nf; ++f) {
        const std::size_t i = static_cast<std::size_t>(d) * prow + f, c = d * row + f;
        pzr[i] = zr[c];
        pzi[i] = zi[c];
        pkx[i] = pt.gkx[c];
        pky[i] = pt.gky[c];
      }
    }
  } else {
    acc.resize(static_cast<std::size_t>(kRows) * nq * row);
  }
  auto at = [&](int quantity, int q) { return acc.data() + (quantity * nq + q) * row; };
  Complex* eta = bins->eta.data();
  Complex *phi = nullptr, *u = nullptr, *v = nullptr, *w = nullptr;
  if constexpr (kKinematics) {
    phi = bins->phi.data();
    u = bins->u.data();
    v = bins->v.data();
    w = bins->w.data();
  }
  // Adds kernel term t (sum or difference) with sums (s0, sx, sy) into bin b, the potential's
  // depth factors fc (cosh) and fs (sinh) given.
  auto add_term = [&](const SecondOrderTerm& t, int b, Complex s0, Complex sx, Complex sy,
                      double fc, double fs) {
    eta[b] += mul(t.eta, s0);
    if constexpr (kKinematics) {
      const Complex cf = t.potential * fc;
      const Complex cu = mul(cf, sx), cv = mul(cf, sy);
      phi[b] += mul(cf, s0);
      u[b] += Complex(-cu.imag(), cu.real());  // i cf sx
      v[b] += Complex(-cv.imag(), cv.real());
      w[b] += mul(t.potential * fs, s0);
    }
  };
  // The same with entry e's depth factors formed here.
  auto apply = [&](const SecondOrderTerm& t, const PairTable::Depth& dp, int b, Complex s0,
                   Complex sx, Complex sy) {
    double fc = 0.0, fs = 0.0;
    if constexpr (kKinematics) depth_factors(dp.k, dp.e2, dp.inv, z, h, &fc, &fs);
    add_term(t, b, s0, sx, sy, fc, fs);
  };
  // The depth factors of the entries within one frequency (per delta q, and the component with
  // itself at nq), each formed once per frequency instead of once per direction pair: the
  // same function of the same arguments.
  thread_local std::vector<double> within_fc, within_fs;
  thread_local std::vector<int> within_fa;
  within_fc.assign(2 * static_cast<std::size_t>(nq + 1), 0.0);
  within_fs.assign(within_fc.size(), 0.0);
  within_fa.assign(within_fc.size(), -1);
  auto apply_within = [&](const SecondOrderTerm& t, const PairTable::Depth& dp, int b, Complex s0,
                          Complex sx, Complex sy, int fa, std::size_t slot) {
    if constexpr (kKinematics) {
      if (within_fa[slot] != fa) {
        depth_factors(dp.k, dp.e2, dp.inv, z, h, &within_fc[slot], &within_fs[slot]);
        within_fa[slot] = fa;
      }
    }
    add_term(t, b, s0, sx, sy, within_fc[slot], within_fs[slot]);
  };
  for (int fa = 0; fa < nf; ++fa) {
    poll_interrupt();
    // Pairs within the frequency fa: cells da <= db (the component with itself on da == db).
    for (int da = 0; da < nd; ++da) {
      const Complex a(zr[da * row + fa], zi[da * row + fa]);
      if (a == Complex(0.0, 0.0)) continue;
      const double kxa = pt.gkx[da * row + fa], kya = pt.gky[da * row + fa];
      for (int db = da; db < nd; ++db) {
        const Complex b(zr[db * row + fa], zi[db * row + fa]);
        if (b == Complex(0.0, 0.0)) continue;
        const double kxb = pt.gkx[db * row + fa], kyb = pt.gky[db * row + fa];
        const int q = da == db ? nq : table.delta_index(da, db);
        const int e = da == db ? table.self_entry(fa) : table.pair_entry(fa, fa, q);
        const BoundPairKernel& kern = table.entry(static_cast<std::size_t>(e));
        const Complex zs = mul(a, b);
        const std::size_t slot = 2 * static_cast<std::size_t>(q);
        apply_within(kern.sum, pt.dsum[e], 2 * pt.ubin[fa], zs, (kxa + kxb) * zs, (kya + kyb) * zs,
                     fa, slot);
        if (da != db) {
          const Complex zd = mul(b, std::conj(a));
          apply_within(kern.difference, pt.ddiff[e], 0, zd, (kxb - kxa) * zd, (kyb - kya) * zd, fa,
                       slot + 1);
        }
      }
    }
    if (fa + 1 >= nf) continue;
    if (simd_rows) {
      // The same sums and entries with four frequencies fb a batch (simd_kernels.hpp).
      const std::size_t n = static_cast<std::size_t>(nf - fa - 1);
      const std::size_t lp = PairTable::padded(n);
      row_out.assign(detail::kPairOutputs * lp, 0.0);
      detail::PairSumRow in;
      in.zr = pzr.data();
      in.zi = pzi.data();
      in.kx = pkx.data();
      in.ky = pky.data();
      in.row = prow;
      in.pair_da = pt.pair_da.data();
      in.pair_db = pt.pair_db.data();
      in.pair_first = pt.pair_first.data();
      in.nq = static_cast<std::size_t>(nq);
      if (pt.coef.empty()) {
        row_coef.resize(static_cast<std::size_t>(nq) * detail::kPairCoefs * lp);
        pt.coef_rows(fa, row_coef.data());
        in.coef = row_coef.data();
      } else {
        in.coef = pt.coef.data() + pt.coef_first[fa];
      }
      in.lp = lp;
      in.fa = static_cast<std::size_t>(fa);
      in.n = n;
      in.z = z;
      in.depth = h;
      in.kinematics = kKinematics;
      detail::pair_sums_row(in, row_out.data());
      const double* o = row_out.data();
      for (std::size_t j = 0; j < n; ++j) {
        const int fb = fa + 1 + static_cast<int>(j);
        const int bs = pt.ubin[fa] + pt.ubin[fb], bd = pt.ubin[fb] - pt.ubin[fa];
        eta[bs] += Complex(o[j], o[lp + j]);
        eta[bd] += Complex(o[10 * lp + j], o[11 * lp + j]);
        if constexpr (kKinematics) {
          phi[bs] += Complex(o[2 * lp + j], o[3 * lp + j]);
          u[bs] += Complex(o[4 * lp + j], o[5 * lp + j]);
          v[bs] += Complex(o[6 * lp + j], o[7 * lp + j]);
          w[bs] += Complex(o[8 * lp + j], o[9 * lp + j]);
          phi[bd] += Complex(o[12 * lp + j], o[13 * lp + j]);
          u[bd] += Complex(o[14 * lp + j], o[15 * lp + j]);
          v[bd] += Complex(o[16 * lp + j], o[17 * lp + j]);
          w[bd] += Complex(o[18 * lp + j], o[19 * lp + j]);
        }
      }
      continue;
    }
    // Pairs with the higher frequencies fb > fa, per direction pair, element-wise over fb.
    std::fill(acc.begin(), acc.end(), 0.0);
    for (int da = 0; da < nd; ++da) {
      const double ar = zr[da * row + fa], ai = zi[da * row + fa];
      if (ar == 0.0 && ai == 0.0) continue;
      const double kxa = pt.gkx[da * row + fa], kya = pt.gky[da * row + fa];
      for (int db = 0; db < nd; ++db) {
        const int q = table.delta_index(da, db);
        const std::size_t off = static_cast<std::size_t>(db) * row;
        (kKinematics ? accumulate_row_kinematics : accumulate_row_elevation)(
            ar, ai, kxa, kya, zr.data() + off, zi.data() + off, pt.gkx.data() + off,
            pt.gky.data() + off, fa + 1, nf, at(0, q), at(1, q), at(2, q), at(3, q),
            kKinematics ? at(4, q) : nullptr, kKinematics ? at(5, q) : nullptr,
            kKinematics ? at(6, q) : nullptr, kKinematics ? at(7, q) : nullptr,
            kKinematics ? at(8, q) : nullptr, kKinematics ? at(9, q) : nullptr,
            kKinematics ? at(10, q) : nullptr, kKinematics ? at(11, q) : nullptr);
      }
    }
    // Entries (fa, fb, q) are contiguous in q.
    for (int fb = fa + 1; fb < nf; ++fb) {
      for (int q = 0; q < nq; ++q) {
        const Complex s0(at(0, q)[fb], at(1, q)[fb]), d0(at(2, q)[fb], at(3, q)[fb]);
        if (s0 == Complex(0.0, 0.0) && d0 == Complex(0.0, 0.0)) continue;
        const int e = table.pair_entry(fa, fb, q);
        const BoundPairKernel& kern = table.entry(static_cast<std::size_t>(e));
        Complex sx, sy, dx, dy;
        if constexpr (kKinematics) {
          sx = Complex(at(4, q)[fb], at(5, q)[fb]);
          sy = Complex(at(6, q)[fb], at(7, q)[fb]);
          dx = Complex(at(8, q)[fb], at(9, q)[fb]);
          dy = Complex(at(10, q)[fb], at(11, q)[fb]);
        }
        apply(kern.sum, pt.dsum[e], pt.ubin[fa] + pt.ubin[fb], s0, sx, sy);
        apply(kern.difference, pt.ddiff[e], pt.ubin[fb] - pt.ubin[fa], d0, dx, dy);
      }
    }
  }
}

std::shared_ptr<WaveField::PointBins> WaveField::compute_bins(double x, double y, double z,
                                                              bool kinematics,
                                                              bool include_linear) const {
  auto bins = std::make_shared<PointBins>();
  const std::size_t nb = static_cast<std::size_t>(2 * max_bin_ + 1);
  bins->eta.assign(nb, Complex(0.0, 0.0));
  bins->kinematics = kinematics;
  bins->z = z;
  if (kinematics) {
    bins->phi.assign(nb, Complex(0.0, 0.0));
    bins->u = bins->v = bins->w = bins->phi;
  }
  const std::size_t n_comp = components_.size();
  std::vector<Complex> zc(n_comp);
  for (std::size_t n = 0; n < n_comp; ++n) {
    zc[n] = amp_[n] * std::polar(1.0, kx_[n] * x + ky_[n] * y);
    if (include_linear) bins->eta[bin_[n]] += zc[n];
  }
  const double h = basin_.depth;
  const double z_eval = std::min(z, 0.0);
  if (pairs_ && pairs_->use_grid) {
    if (kinematics) {
      grid_pair_sums<true>(zc, z_eval, bins.get());
    } else {
      grid_pair_sums<false>(zc, z_eval, bins.get());
    }
  } else if (pairs_) {
    const detail::PairTable& table = pairs_->table;
    std::vector<double> fc_sum, fs_sum, fc_diff, fs_diff;
    if (kinematics) {
      const std::size_t ne = table.n_entries();
      fc_sum.resize(ne);
      fs_sum.resize(ne);
      fc_diff.resize(ne);
      fs_diff.resize(ne);
      for (std::size_t e = 0; e < ne; ++e) {
        const BoundPairKernel& k = table.entry(e);
        fc_sum[e] = detail::cosh_profile(k.sum.wave_number, z_eval, h);
        fs_sum[e] = k.sum.wave_number * detail::sinh_profile(k.sum.wave_number, z_eval, h);
        fc_diff[e] = detail::cosh_profile(k.difference.wave_number, z_eval, h);
        fs_diff[e] =
            k.difference.wave_number * detail::sinh_profile(k.difference.wave_number, z_eval, h);
      }
    }
    Complex* eta = bins->eta.data();
    for (std::size_t m = 0; m < n_comp; ++m) {
      poll_interrupt();
      for (std::size_t n = 0; n <= m; ++n) {
        const int e = table.entry_index(static_cast<int>(n), static_cast<int>(m));
        const BoundPairKernel& kern = table.entry(static_cast<std::size_t>(e));
        const Complex zs = zc[m] * zc[n];
        const int bs = bin_[m] + bin_[n];
        eta[bs] += kern.sum.eta * zs;
        if (kinematics) {
          const Complex c = kern.sum.potential * zs;
          const Complex cf = c * fc_sum[e];
          bins->phi[bs] += cf;
          bins->u[bs] += kI * (kx_[m] + kx_[n]) * cf;
          bins->v[bs] += kI * (ky_[m] + ky_[n]) * cf;
          bins->w[bs] += c * fs_sum[e];
        }
        if (n == m) continue;
        const Complex zd = zc[m] * std::conj(zc[n]);
        const int bd = bin_[m] - bin_[n];
        eta[bd] += kern.difference.eta * zd;
        if (kinematics) {
          const Complex c = kern.difference.potential * zd;
          const Complex cf = c * fc_diff[e];
          bins->phi[bd] += cf;
          bins->u[bd] += kI * (kx_[m] - kx_[n]) * cf;
          bins->v[bd] += kI * (ky_[m] - ky_[n]) * cf;
          bins->w[bd] += c * fs_diff[e];
        }
      }
    }
  }
  if (free_in_field_) {
    // Free waves: linear waves at second-order frequencies; their depth profiles depend on
    // the bin only.
    std::vector<double> cz, sz;
    if (kinematics) {
      cz.assign(nb, 0.0);
      sz.assign(nb, 0.0);
      std::vector<char> done(nb, 0);
      for (std::size_t q = 0; q < free_waves_.size(); ++q) {
        const int b = free_bin_[q];
        if (done[b]) continue;
        done[b] = 1;
        cz[b] = detail::cosh_profile(free_waves_[q].k, z_eval, h);
        sz[b] = free_waves_[q].k * detail::sinh_profile(free_waves_[q].k, z_eval, h);
      }
    }
    // The free waves' phases at the point, their sines and cosines all at once (the vector
    // sincos: tens of thousands of free waves in a spread sea).
    thread_local std::vector<double> free_phase, free_sin, free_cos;
    const std::size_t n_free = free_waves_.size();
    free_phase.resize(n_free);
    free_sin.resize(n_free);
    free_cos.resize(n_free);
    for (std::size_t q = 0; q < n_free; ++q) {
      free_phase[q] = free_waves_[q].phase + free_kx_[q] * x + free_ky_[q] * y;
    }
    detail::sincos_array(free_phase, free_sin, free_cos);
    // The linear potential at z = 0, phi = (-i g / omega) zf, and i kx phi cz, i ky phi cz, as
    // their real and imaginary parts (the products of the complex forms less their zero terms:
    // the same values).
    for (std::size_t q = 0; q < n_free; ++q) {
      const auto& f = free_waves_[q];
      const Complex zf(f.amplitude * free_cos[q], f.amplitude * free_sin[q]);
      const int b = free_bin_[q];
      bins->eta[b] += zf;
      if (kinematics) {
        const double gw = free_g_over_omega_[q];
        const double phi_r = gw * zf.imag(), phi_i = -(gw * zf.real());
        const double pc_r = phi_r * cz[b], pc_i = phi_i * cz[b];
        bins->phi[b] += Complex(pc_r, pc_i);
        bins->u[b] += Complex(-(free_kx_[q] * pc_i), free_kx_[q] * pc_r);
        bins->v[b] += Complex(-(free_ky_[q] * pc_i), free_ky_[q] * pc_r);
        bins->w[b] += Complex(phi_r * sz[b], phi_i * sz[b]);
      }
    }
  }
  if (kinematics) {
    constexpr std::size_t kBlock = detail::kSecondOrderBlock;
    const std::size_t blocks = (nb + kBlock - 1) / kBlock;
    bins->lanes.assign(detail::kSecondOrderBlockDoubles * blocks, 0.0);
    for (std::size_t j = 0; j < nb; ++j) {
      double* l = bins->lanes.data() + detail::kSecondOrderBlockDoubles * (j / kBlock);
      const std::size_t i = j % kBlock;
      const Complex q[4] = {bins->u[j], bins->v[j], bins->w[j], bins->eta[j]};
      for (int c = 0; c < 4; ++c) {
        l[8 * i + c] = q[c].real();
        l[8 * i + 4 + c] = q[c].imag();
      }
      l[32 + i] = bins->phi[j].real();
      l[36 + i] = bins->phi[j].imag();
    }
  }
  return bins;
}

void WaveField::prepare_points(std::span<const Eigen::Vector3d> points) {
  std::vector<Anchor> anchors;
  anchors.reserve(points.size());
  for (const auto& p : points) {
    anchors.push_back(Anchor{p, compute_bins(p.x(), p.y(), p.z(), true, false), 0.0});
  }
  for (auto& a : anchors) {
    double nearest2 = std::numeric_limits<double>::infinity();
    for (const auto& b : anchors) {
      if (&a != &b) nearest2 = std::min(nearest2, (a.p - b.p).squaredNorm());
    }
    a.alone2 = 0.49 * 0.49 * nearest2;
  }
  anchors_ = std::move(anchors);
}

int WaveField::nearest_anchor(const Eigen::Vector3d& p) const {
  const bool kinematics = std::isfinite(p.z());
  int best = -1;
  double best_d2 = options_.anchor_radius * options_.anchor_radius;
  for (std::size_t i = 0; i < anchors_.size(); ++i) {
    const Anchor& a = anchors_[i];
    const double d2 = kinematics ? (a.p - p).squaredNorm() : (a.p - p).head<2>().squaredNorm();
    if (d2 <= best_d2) {
      best_d2 = d2;
      best = static_cast<int>(i);
    }
  }
  return best;
}

std::shared_ptr<const WaveField::PointBins> WaveField::second_order_bins(
    const Eigen::Vector3d& p) const {
  const bool kinematics = std::isfinite(p.z());
  if (const int best = nearest_anchor(p); best >= 0) {
    return anchors_[static_cast<std::size_t>(best)].bins;
  }
  const auto key =
      std::make_tuple(p.x(), p.y(), kinematics ? p.z() : std::numeric_limits<double>::infinity());
  {
    std::lock_guard<std::mutex> lock(cache_mutex_);
    auto it = cache_.find(key);
    if (it != cache_.end()) return it->second;
  }
  std::shared_ptr<const PointBins> bins =
      compute_bins(p.x(), p.y(), kinematics ? p.z() : 0.0, kinematics, false);
  std::lock_guard<std::mutex> lock(cache_mutex_);
  if (cache_.size() < kMaxCachedPoints) cache_.emplace(key, bins);
  return bins;
}

void WaveField::time_factors(double t, std::vector<Complex>* w) const {
  const std::size_t nb = static_cast<std::size_t>(2 * max_bin_ + 1);
  w->resize(nb);
  const Complex w1 = std::polar(1.0, -2.0 * std::numbers::pi * df_ * t);
  Complex acc(1.0, 0.0);
  for (std::size_t j = 0; j < nb; ++j) {
    // Re-anchor every 64 bins to keep the power at round-off.
    if (j % 64 == 0)
      acc = std::polar(1.0, -2.0 * std::numbers::pi * df_ * t * static_cast<double>(j));
    (*w)[j] = acc;
    acc *= w1;
  }
}

double WaveField::linear_elevation(double x, double y, double t) const {
  double s = 0.0;
  for (std::size_t n = 0; n < components_.size(); ++n) {
    const auto& c = components_[n];
    s += c.amplitude * std::cos(kx_[n] * x + ky_[n] * y - c.omega * t + c.phase);
  }
  return s;
}

double WaveField::second_order_elevation(double x, double y, double t) const {
  if (!pairs_) return 0.0;
  const auto bins =
      second_order_bins(Eigen::Vector3d(x, y, std::numeric_limits<double>::infinity()));
  std::vector<Complex> w;
  time_factors(t, &w);
  return real_dot(bins->eta, w);
}

double WaveField::elevation(double x, double y, double t) const {
  return linear_elevation(x, y, t) + second_order_elevation(x, y, t);
}

detail::FirstOrderCells WaveField::first_order_cells() const {
  const std::size_t cells = first_nd_ * first_nf_;
  const double* c = first_cells_.data();
  return {c,
          c + cells,
          c + 2 * cells,
          c + 3 * cells,
          c + 4 * cells,
          c + 5 * cells,
          c + 6 * cells,
          first_nd_,
          first_nf_,
          first_max_[0],
          first_max_[1],
          first_max_[2],
          first_max_[3]};
}

KinematicsSample WaveField::sample(const Eigen::Vector3d& p, double t) const {
  return sample_with(p, t, nullptr, nullptr);
}

// Per point: the position of its phasors, how many calls since they were exact, and the
// phasors (pr, pi: first_nd_ * first_nf_ each, in the cells' layout); per call the time
// factors of the frequencies at the last time.
struct WaveField::Track final : PointTrack {
  const WaveField* owner = nullptr;
  std::size_t cells = 0;
  std::vector<double> x, y;
  std::vector<int> since_exact;  // -1: never evaluated
  std::vector<int> anchor;       // the anchor found last (index into anchors_), -1: none
  std::vector<double> pr, pi;    // point i at [i * cells, (i + 1) * cells)
  double t = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> wr, wi;  // e^{-i omega_f t} per frequency (first_nf_, zero padding)
};

std::unique_ptr<PointTrack> WaveField::track(std::size_t n_points) const {
  if (first_cells_.empty() || !detail::cpu_has_simd_kernels()) return nullptr;
  auto tr = std::make_unique<Track>();
  tr->owner = this;
  tr->cells = first_nd_ * first_nf_;
  tr->x.assign(n_points, 0.0);
  tr->y.assign(n_points, 0.0);
  tr->since_exact.assign(n_points, -1);
  tr->anchor.assign(n_points, -1);
  tr->pr.assign(n_points * tr->cells, 0.0);
  tr->pi.assign(n_points * tr->cells, 0.0);
  tr->wr.assign(first_nf_, 0.0);
  tr->wi.assign(first_nf_, 0.0);
  return tr;
}

void WaveField::sample_tracked(std::span<const Eigen::Vector3d> points, double t, PointTrack* track,
                               std::span<KinematicsSample> out) const {
  auto* tr = dynamic_cast<Track*>(track);
  if (track != nullptr && (tr == nullptr || tr->owner != this)) {
    throw std::invalid_argument("sample_tracked: the track was made by another wave model");
  }
  if (tr == nullptr || !detail::simd_kernels_available() || !std::isfinite(t)) {
    WaveKinematics::sample_tracked(points, t, nullptr, out);
    return;
  }
  if (out.size() != points.size() || points.size() != tr->x.size()) {
    throw std::invalid_argument("sample_tracked: " + std::to_string(points.size()) +
                                " points and " + std::to_string(out.size()) +
                                " outputs for a track of " + std::to_string(tr->x.size()) +
                                " points");
  }
  if (!(tr->t == t)) {
    for (std::size_t f = 0; f < unique_bin_.size(); ++f) {
      const double wt = 2.0 * std::numbers::pi * df_ * unique_bin_[f] * t;
      tr->wr[f] = std::cos(wt);
      tr->wi[f] = -std::sin(wt);
    }
    tr->t = t;
  }
  const std::size_t cells = tr->cells;
  const detail::FirstOrderCells grid = first_order_cells();
  thread_local std::vector<double> sums;
  sums.resize(detail::kFirstOrderSums * first_nf_);
  // Points along a line: the cell rotations of the spacing (rot_sx, rot_sy), the phasors of
  // the point before (prev_r, prev_i: its track's or a scratch buffer's; null when it was not
  // tracked) and two scratch buffers taken in turn.
  thread_local std::vector<double> chain_r, chain_i, scratch;
  chain_r.resize(cells);
  chain_i.resize(cells);
  scratch.resize(4 * cells);
  bool have_rotation = false;
  double rot_sx = 0.0, rot_sy = 0.0, prev_x = 0.0, prev_y = 0.0;
  const double* prev_r = nullptr;
  const double* prev_i = nullptr;
  int buffer = 0;
  auto residual = [this](double ex, double ey) {
    return first_max_[0] * std::abs(ex) + first_max_[1] * std::abs(ey);
  };
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double x = points[i].x(), y = points[i].y();
    if (!std::isfinite(x) || !std::isfinite(y)) {
      out[i] = sample_with(points[i], t, nullptr, nullptr);
      tr->since_exact[i] = -1;
      prev_r = prev_i = nullptr;
      continue;
    }
    // Points along a line ("Points along a line" in docs/waves.md): from the point before it
    // when the spacing is the rotation's (to a residual below detail::kChainMaxResidual), or
    // when the next point continues this spacing (then the rotations of this spacing first).
    bool chained = false;
    if (prev_r != nullptr) {
      const double sx = x - prev_x, sy = y - prev_y;
      if (have_rotation && residual(sx - rot_sx, sy - rot_sy) <= detail::kChainMaxResidual) {
        chained = true;
      } else if (i + 1 < points.size()) {
        const double nx = points[i + 1].x() - x, ny = points[i + 1].y() - y;
        if (residual(nx - sx, ny - sy) <= detail::kChainMaxResidual) {
          detail::cell_rotations(grid, sx, sy, chain_r.data(), chain_i.data());
          have_rotation = true;
          rot_sx = sx;
          rot_sy = sy;
          chained = true;
        }
      }
      if (chained) {
        double* cr = scratch.data() + static_cast<std::size_t>(buffer) * 2 * cells;
        double* ci = cr + cells;
        buffer ^= 1;
        detail::chained_first_order_sums(grid, chain_r.data(), chain_i.data(), sx - rot_sx,
                                         sy - rot_sy, prev_r, prev_i, tr->wr.data(), tr->wi.data(),
                                         cr, ci, sums.data());
        tr->since_exact[i] = -1;  // its own phasors were not carried: exact when next needed
        prev_r = cr;
        prev_i = ci;
      }
    }
    prev_x = x;
    prev_y = y;
    double* pr = tr->pr.data() + i * cells;
    double* pi = tr->pi.data() + i * cells;
    const double dx = x - tr->x[i], dy = y - tr->y[i];
    const bool moved = dx != 0.0 || dy != 0.0;
    const double angle = first_max_[0] * std::abs(dx) + first_max_[1] * std::abs(dy);
    if (chained) {
      // the sums are this point's
    } else if (tr->since_exact[i] < 0 || (moved && (tr->since_exact[i] >= kTrackResync ||
                                                    !(angle <= detail::kTrackMaxAngle)))) {
      detail::first_order_phasors(grid, x, y, pr, pi);
      tr->x[i] = x;
      tr->y[i] = y;
      tr->since_exact[i] = 0;
      detail::tracked_first_order_sums(grid, false, 0.0, 0.0, tr->wr.data(), tr->wi.data(), pr, pi,
                                       sums.data());
    } else {
      detail::tracked_first_order_sums(grid, moved, dx, dy, tr->wr.data(), tr->wi.data(), pr, pi,
                                       sums.data());
      if (moved) {
        tr->x[i] = x;
        tr->y[i] = y;
        ++tr->since_exact[i];
      }
    }
    if (!chained) {
      prev_r = pr;
      prev_i = pi;
    }
    // The point's anchor: the one found last while the point stays within 0.49 of that
    // anchor's distance to its nearest other anchor (then no other is as near: the scan of
    // second_order_bins would find it again), else the scan.
    const std::shared_ptr<const PointBins>* anchor = nullptr;
    if (pairs_) {
      int& a = tr->anchor[i];
      const bool kinematics = std::isfinite(points[i].z());
      if (a >= static_cast<int>(anchors_.size())) a = -1;  // anchors prepared again
      if (a >= 0 && kinematics) {
        const Anchor& an = anchors_[static_cast<std::size_t>(a)];
        const double d2 = (an.p - points[i]).squaredNorm();
        if (!(d2 <= options_.anchor_radius * options_.anchor_radius && d2 < an.alone2)) a = -1;
      }
      if (a < 0 && kinematics) a = nearest_anchor(points[i]);
      if (a >= 0 && kinematics) anchor = &anchors_[static_cast<std::size_t>(a)].bins;
    }
    out[i] = sample_with(points[i], t, sums.data(), anchor);
  }
}

KinematicsSample WaveField::sample_with(const Eigen::Vector3d& p, double t,
                                        const double* first_sums,
                                        const std::shared_ptr<const PointBins>* anchor) const {
  KinematicsSample s;
  const double h = basin_.depth, g = options_.gravity, rho = options_.water_density;
  // The time factors depend on t only (and the bin grid): one evaluation serves every point
  // sampled at the same time (a floater's strips at one kinematics node).
  struct TimeFactors {
    bool valid = false;
    double df = 0.0, t = 0.0;
    std::vector<Complex> w;
    std::vector<double> wr, wi;
  };
  thread_local TimeFactors tf;
  const std::size_t nb = static_cast<std::size_t>(2 * max_bin_ + 1);
  if (!(tf.valid && tf.df == df_ && tf.t == t && tf.w.size() == nb)) {
    time_factors(t, &tf.w);
    // Zero padding to whole blocks of detail::second_order_sums.
    const std::size_t padded = (nb + detail::kSecondOrderBlock - 1) / detail::kSecondOrderBlock *
                               detail::kSecondOrderBlock;
    tf.wr.assign(padded, 0.0);
    tf.wi.assign(padded, 0.0);
    for (std::size_t j = 0; j < nb; ++j) {
      tf.wr[j] = tf.w[j].real();
      tf.wi[j] = tf.w[j].imag();
    }
    tf.df = df_;
    tf.t = t;
    tf.valid = true;
  }
  const std::vector<Complex>& w = tf.w;
  const bool simd = detail::simd_kernels_available();
  const std::size_t n_comp = components_.size();
  const std::size_t n_freq = unique_k_.size();
  // First order: c_n = a_n e^{i (k_n . x - omega_n t + phi_n)} = cr_n + i ci_n (omega_n on
  // its bin, as the time factors w of the second order), all phases through one vector sincos.
  thread_local std::vector<double> phase, sn, cs;
  const double x = p.x(), y = p.y();
  const bool first_kernel = simd && !first_cells_.empty();
  if (!first_kernel) {
    phase.resize(n_comp);
    sn.resize(n_comp);
    cs.resize(n_comp);
    for (std::size_t n = 0; n < n_comp; ++n) {
      phase[n] = kx_[n] * x + ky_[n] * y + phase_[n] - omega_bin_[n] * t;
    }
    detail::sincos_array(phase, sn, cs);
  }
  // Per frequency, the sums over its components (directions) that the kinematics need; the
  // depth profiles then multiply them (they depend on the frequency and z only):
  //   u = cz [sum g kx/omega cr, sum g ky/omega cr] and sz sum g k/omega ci,
  //   a = g cz [sum kx ci, sum ky ci] and -g sz sum k cr, p = rho g cz sum cr.
  struct FrequencySums {
    double cr = 0.0, gkx_cr = 0.0, gky_cr = 0.0, gk_ci = 0.0, kx_ci = 0.0, ky_ci = 0.0, k_cr = 0.0;
  };
  thread_local std::vector<FrequencySums> sums;
  sums.resize(n_freq);
  double eta1 = 0.0;
  thread_local std::vector<double> lane_sums;
  if (first_kernel) {
    // The same sums with four frequencies per batch (simd_kernels.hpp).
    lane_sums.resize(detail::kFirstOrderSums * first_nf_);
    const detail::FirstOrderCells grid = first_order_cells();
    if (first_sums == nullptr) {
      detail::first_order_sums(grid, x, y, t, lane_sums.data());
      first_sums = lane_sums.data();
    }
    // The scalar path's sums from the kernel's, only where the scalar profiles need them (the
    // linear extrapolation above the SWL): the per-frequency factors g / omega and k taken out
    // of the sums over directions. Elsewhere the elevation is all that is needed here.
    const double* l = first_sums;
    const std::size_t nf = first_nf_;
    if (options_.stretching == Stretching::kLinearExtrapolation && p.z() > 0.0) {
      for (std::size_t f = 0; f < n_freq; ++f) {
        const double gw = first_g_over_omega_[f], k = unique_k_[f];
        sums[f] = FrequencySums{l[f],
                                gw * l[2 * nf + f],
                                gw * l[3 * nf + f],
                                gw * k * l[nf + f],
                                l[4 * nf + f],
                                l[5 * nf + f],
                                k * l[f]};
      }
    }
    for (std::size_t f = 0; f < n_freq; ++f) eta1 += l[f];
  }
  for (std::size_t f = 0; f < n_freq && !first_kernel; ++f) {
    FrequencySums q;  // a local, so that the sums stay in registers
    for (std::size_t n = freq_first_[f]; n < freq_first_[f + 1]; ++n) {
      const double cr = abs_amp_[n] * cs[n], ci = abs_amp_[n] * sn[n];
      q.cr += cr;
      q.gkx_cr += gkx_over_omega_[n] * cr;
      q.gky_cr += gky_over_omega_[n] * cr;
      q.gk_ci += gk_over_omega_[n] * ci;
      q.kx_ci += kx_[n] * ci;
      q.ky_ci += ky_[n] * ci;
      q.k_cr += k_[n] * cr;
    }
    sums[f] = q;
    eta1 += q.cr;
  }
  std::shared_ptr<const PointBins> bins;
  double eta2 = 0.0;
  double lanes[8];  // the second-order sums of detail::second_order_sums
  bool have_lanes = false;
  const double two_pi_df = 2.0 * std::numbers::pi * df_;
  if (pairs_) {
    if (anchor != nullptr) {
      bins = *anchor;
    } else {
      bins = second_order_bins(p);
    }
    if (simd && bins->kinematics) {
      detail::second_order_sums(bins->lanes.data(), nb, tf.wr.data(), tf.wi.data(), two_pi_df,
                                lanes);
      eta2 = lanes[3];
      have_lanes = true;
    } else {
      eta2 = real_dot(bins->eta, w);
    }
  }
  s.elevation = eta1 + eta2;
  const double z = p.z();
  if (z > s.elevation) return s;  // dry: all kinematics zero
  s.wet = true;
  const Stretching mode = options_.stretching;
  if (mode == Stretching::kNone && z > 0.0) return s;

  // First order, exact at p with the chosen stretching: depth profiles per frequency.
  Eigen::Vector3d u1 = Eigen::Vector3d::Zero(), a1 = Eigen::Vector3d::Zero();
  double p1 = 0.0;
  const bool profile_kernel =
      first_kernel && !(mode == Stretching::kLinearExtrapolation && z > 0.0);
  if (profile_kernel) {
    double ze = z;
    if (mode == Stretching::kWheeler) {
      ze = (z - s.elevation) * h / (h + s.elevation);
    } else if (mode == Stretching::kVertical) {
      ze = std::min(z, 0.0);
    }
    double k1[7];
    const detail::FrequencyProfiles freq{first_k_.data(), first_depth_factor_.data(),
                                         first_e2kh_.data(), first_g_over_omega_.data(), first_nf_};
    detail::first_order_profiles(freq, first_sums, ze, h, g, rho, k1);
    u1 = Eigen::Vector3d(k1[0], k1[1], k1[2]);
    a1 = Eigen::Vector3d(k1[3], k1[4], k1[5]);
    p1 = k1[6];
  }
  for (std::size_t f = 0; f < n_freq && !profile_kernel; ++f) {
    const double k = unique_k_[f];
    double cz = 0.0, sz = 0.0;
    if (mode == Stretching::kLinearExtrapolation && z > 0.0) {
      const double th = std::tanh(k * h);
      cz = 1.0 + z * k * th;
      sz = th + z * k;
    } else {
      double ze = z;
      if (mode == Stretching::kWheeler) {
        ze = (z - s.elevation) * h / (h + s.elevation);
      } else if (mode == Stretching::kVertical) {
        ze = std::min(z, 0.0);
      }
      // detail::cosh_profile and sinh_profile with the depth factor 1 / (1 + e^{-2kh}) of
      // the frequency precomputed: two exponentials per frequency and point, not six.
      const double up = std::exp(k * ze), down = std::exp(-k * (ze + 2.0 * h));
      cz = (up + down) * unique_depth_factor_[f];
      sz = (up - down) * unique_depth_factor_[f];
    }
    const FrequencySums& q = sums[f];
    u1.x() += cz * q.gkx_cr;
    u1.y() += cz * q.gky_cr;
    u1.z() += sz * q.gk_ci;
    a1.x() += g * cz * q.kx_ci;
    a1.y() += g * cz * q.ky_ci;
    a1.z() -= g * sz * q.k_cr;
    p1 += rho * g * cz * q.cr;
  }
  s.velocity = u1;
  s.acceleration = a1;
  s.dynamic_pressure = p1;
  if (bins && bins->kinematics) {
    Eigen::Vector3d u2 = Eigen::Vector3d::Zero(), a2 = Eigen::Vector3d::Zero();
    double phit = 0.0;
    if (have_lanes) {
      u2 = Eigen::Vector3d(lanes[0], lanes[1], lanes[2]);
      a2 = Eigen::Vector3d(lanes[4], lanes[5], lanes[6]);
      phit = lanes[7];
    }
    for (std::size_t j = 0; j < w.size() && !have_lanes; ++j) {
      const Complex d = Complex(0.0, -two_pi_df * static_cast<double>(j)) * w[j];
      u2.x() += (bins->u[j] * w[j]).real();
      u2.y() += (bins->v[j] * w[j]).real();
      u2.z() += (bins->w[j] * w[j]).real();
      a2.x() += (bins->u[j] * d).real();
      a2.y() += (bins->v[j] * d).real();
      a2.z() += (bins->w[j] * d).real();
      phit += (bins->phi[j] * d).real();
    }
    s.velocity += u2;
    s.acceleration += a2;
    s.dynamic_pressure += -rho * phit - 0.5 * rho * u1.squaredNorm();
  }
  return s;
}

Eigen::Vector3d WaveField::velocity(const Eigen::Vector3d& p, double t) const {
  return sample(p, t).velocity;
}

Eigen::Vector3d WaveField::acceleration(const Eigen::Vector3d& p, double t) const {
  return sample(p, t).acceleration;
}

double WaveField::dynamic_pressure(const Eigen::Vector3d& p, double t) const {
  return sample(p, t).dynamic_pressure;
}

std::vector<double> WaveField::elevation_series(double x, double y, double t_start, double dt,
                                                std::size_t n) const {
  detail::require_finite("x [m]", x);
  detail::require_finite("y [m]", y);
  detail::require_finite("t_start [s]", t_start);
  detail::require_positive("dt [s]", dt);
  const auto bins = compute_bins(x, y, 0.0, false, true);
  return bin_series(bins->eta, df_, t_start, dt, n);
}

std::vector<double> WaveField::paddle_stroke_series(double t_start, double dt,
                                                    std::size_t n) const {
  detail::require_finite("t_start [s]", t_start);
  detail::require_positive("dt [s]", dt);
  if (options_.generation == Generation::kIdeal) return std::vector<double>(n, 0.0);
  const double y_c = 0.5 * basin_.width;
  std::vector<Complex> bins(static_cast<std::size_t>(2 * max_bin_ + 1), Complex(0.0, 0.0));
  for (std::size_t m = 0; m < components_.size(); ++m) {
    const auto& c = components_[m];
    bins[bin_[m]] += flap_stroke_per_amplitude(c.k, c.direction, basin_) * amp_[m] *
                     std::polar(1.0, ky_[m] * y_c);
  }
  if (options_.generation == Generation::kFlap2) {
    // The second-order stroke whose propagating wave is minus the spurious free wave.
    for (std::size_t q = 0; q < free_waves_.size(); ++q) {
      const auto& f = free_waves_[q];
      const Complex a = std::polar(f.amplitude, f.phase + f.k * std::sin(f.direction) * y_c);
      bins[free_bin_[q]] += -flap_stroke_per_amplitude(f.k, f.direction, basin_) * a;
    }
  }
  return bin_series(bins, df_, t_start, dt, n);
}

}  // namespace basintwin::waves
