#include "engine/waves/second_order.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <string>
#include <utility>

#include "engine/waves/interrupt.hpp"
#include "engine/waves/pair_table.hpp"
#include "engine/waves/simd_kernels.hpp"
#include "engine/waves/sincos.hpp"
#include "engine/waves/validation.hpp"
#include "engine/waves/wavemaker.hpp"

namespace basintwin::waves {
namespace {

using Complex = std::complex<double>;
constexpr Complex kI(0.0, 1.0);

// Complex product without the NaN/Inf recovery of operator* (all operands are finite here).
inline Complex mul(const Complex& a, const Complex& b) {
  return Complex(a.real() * b.real() - a.imag() * b.imag(),
                 a.real() * b.imag() + a.imag() * b.real());
}

// First-order quantities at z = 0 per unit complex amplitude (linear potential
// phi1 = Re[-i g A / omega cosh(k(z+h))/cosh(kh) e^{i(k.x - omega t)}]).
struct SurfaceFields {
  Complex eta, phi_tz, u, v, w, eta_x, eta_y, phi_zz;
};

SurfaceFields surface_fields(double omega, double k, double theta, double g) {
  SurfaceFields f;
  f.eta = 1.0;
  f.phi_tz = -omega * omega;
  f.u = g * k * std::cos(theta) / omega;
  f.v = g * k * std::sin(theta) / omega;
  f.w = -kI * omega;
  f.eta_x = kI * k * std::cos(theta);
  f.eta_y = kI * k * std::sin(theta);
  f.phi_zz = -kI * g * k * k / omega;
  return f;
}

// Coefficient of a product of two real first-order fields F and G (each Re sum_n F_n
// e^{i theta_n}) for the unordered pair: sum frequency and difference frequency (n the
// higher). Re F Re G = 1/2 Re sum_nm [F_n G_m e^{i(theta_n + theta_m)} + F_n G_m* e^{i(...-...)}].
struct PairProduct {
  bool same;
  Complex sum(Complex fn, Complex gn, Complex fm, Complex gm) const {
    return same ? 0.5 * fn * gn : 0.5 * (fn * gm + fm * gn);
  }
  Complex diff(Complex fn, Complex gn, Complex fm, Complex gm) const {
    return 0.5 * (fn * std::conj(gm) + std::conj(fm) * gn);
  }
};

}  // namespace

BoundPairKernel bound_pair_kernel(double omega_n, double k_n, double theta_n, double omega_m,
                                  double k_m, double theta_m, double depth, bool same_component,
                                  double g) {
  const SurfaceFields a = surface_fields(omega_n, k_n, theta_n, g);
  const SurfaceFields b = surface_fields(omega_m, k_m, theta_m, g);
  const PairProduct pp{same_component};
  const double cos_gamma = std::cos(theta_n - theta_m);

  // Second-order combined free-surface condition (z = 0), forcing Q:
  //   phi2_tt + g phi2_z = -d/dt(eta1 phi1_tz) - 1/2 d/dt |grad phi1|^2
  //                        + g grad_h phi1 . grad_h eta1 - g eta1 phi1_zz,
  // and the dynamic condition eta2 = -(1/g) (phi2_t + eta1 phi1_tz + 1/2 |grad phi1|^2).
  // For a term e^{i(K.x - Omega t)}: d/dt -> -i Omega; phi2 = Phi cosh(K(z+h))/cosh(Kh), so the
  // left side is (g K tanh(K h) - Omega^2) Phi.
  auto term = [&](bool sum) -> SecondOrderTerm {
    auto prod = [&](Complex SurfaceFields::*f, Complex SurfaceFields::*h) {
      return sum ? pp.sum(a.*f, a.*h, b.*f, b.*h) : pp.diff(a.*f, a.*h, b.*f, b.*h);
    };
    const double omega = sum ? omega_n + omega_m : omega_n - omega_m;
    const double k2 = k_n * k_n + k_m * k_m + (sum ? 2.0 : -2.0) * k_n * k_m * cos_gamma;
    const double big_k = std::sqrt(std::max(0.0, k2));
    SecondOrderTerm out;
    out.wave_number = big_k;
    if (!sum && same_component) return out;
    const double lhs = g * big_k * std::tanh(big_k * depth) - omega * omega;
    // Only a component with itself (or an exact duplicate) has K = 0 and Omega = 0.
    if (std::abs(lhs) <= 1e-300 || (big_k < 1e-12 && std::abs(omega) < 1e-12)) return out;
    const Complex eta_phitz = prod(&SurfaceFields::eta, &SurfaceFields::phi_tz);
    const Complex grad2 = prod(&SurfaceFields::u, &SurfaceFields::u) +
                          prod(&SurfaceFields::v, &SurfaceFields::v) +
                          prod(&SurfaceFields::w, &SurfaceFields::w);
    const Complex ugrad = prod(&SurfaceFields::u, &SurfaceFields::eta_x) +
                          prod(&SurfaceFields::v, &SurfaceFields::eta_y);
    const Complex eta_phizz = prod(&SurfaceFields::eta, &SurfaceFields::phi_zz);
    const Complex q = kI * omega * eta_phitz + kI * omega * 0.5 * grad2 + g * ugrad - g * eta_phizz;
    out.potential = q / lhs;
    out.eta = -(1.0 / g) * (-kI * omega * out.potential + eta_phitz + 0.5 * grad2);
    return out;
  };
  BoundPairKernel kernel;
  kernel.sum = term(true);
  kernel.difference = term(false);
  return kernel;
}

std::vector<LinearComponent> spurious_free_waves(const std::vector<LinearComponent>& components,
                                                 const Basin& basin, double g) {
  basin.validate();
  std::vector<LinearComponent> sorted = components;
  std::stable_sort(
      sorted.begin(), sorted.end(),
      [](const LinearComponent& x, const LinearComponent& y) { return x.omega < y.omega; });
  const detail::FrequencyGrid grid = detail::frequency_grid(sorted);
  const detail::PairTable table(sorted, grid.bins, basin.depth, g);
  return detail::spurious_free_waves(sorted, grid, table, basin, g);
}

namespace detail {
namespace {

// Free waves are truncated so that the dropped amplitudes sum to at most this fraction of the
// sum of all free-wave amplitudes (see spurious_free_waves).
constexpr double kDroppedFreeAmplitude = 1e-3;

}  // namespace

double cosh_profile(double k, double z, double depth) {
  if (k == 0.0) return 1.0;
  return (std::exp(k * z) + std::exp(-k * (z + 2.0 * depth))) / (1.0 + std::exp(-2.0 * k * depth));
}

double sinh_profile(double k, double z, double depth) {
  if (k == 0.0) return 0.0;
  return (std::exp(k * z) - std::exp(-k * (z + 2.0 * depth))) / (1.0 + std::exp(-2.0 * k * depth));
}

namespace {

// integral_0^d e^{-a v} dv and integral_0^d v e^{-a v} dv for a >= 0 (the second by its series
// where a d < 1: 1 - e^{-x} (1 + x) = sum_{n >= 2} (-1)^n (n - 1) x^n / n! loses digits there).
double exp_integral0(double a, double d) { return a == 0.0 ? d : -std::expm1(-a * d) / a; }
double exp_integral1(double a, double d) {
  const double x = a * d;
  if (x < 1.0) {
    double sum = 0.0, xn = 1.0, factorial = 2.0;
    for (int n = 2; n < 40; ++n) {
      const double term = (n % 2 == 0 ? 1.0 : -1.0) * xn * (n - 1) / factorial;
      sum += term;
      if (std::abs(term) <= 1e-18 * std::abs(sum)) break;
      xn *= x;
      factorial *= n + 1;
    }
    return d * d * sum;
  }
  return (-std::expm1(-x) - x * std::exp(-x)) / (a * a);
}

}  // namespace

std::pair<double, double> paddle_integrals(double k, double big_k, double depth,
                                           double hinge_height) {
  const double h = depth, d = depth - hinge_height;
  // (1 + e^{-2kh}) (1 + e^{-2Kh}) C_k C_K is the sum of four exponentials c e^{a z}, and
  // S_k C_K the same with the last two negated: (log c, a) = (0, k + K), (-2Kh, k - K),
  // (-2kh, K - k), (-2(k + K)h, -(k + K)). Each is integrated from its larger end, z = 0 for
  // a >= 0 (v = -z) and z = -d for a < 0 (u = z + d, coefficient c e^{-a d}), so that no
  // exponential grows.
  const double log_c[4] = {0.0, -2.0 * big_k * h, -2.0 * k * h, -2.0 * (k + big_k) * h};
  const double rate[4] = {k + big_k, k - big_k, big_k - k, -(k + big_k)};
  const double sign[4] = {1.0, 1.0, -1.0, -1.0};
  double j1 = 0.0, j2 = 0.0;
  for (int t = 0; t < 4; ++t) {
    const double a = rate[t];
    double i0 = 0.0, i1 = 0.0;  // integral of c e^{a z} and of (z + d) c e^{a z} over [-d, 0]
    if (a >= 0.0) {
      const double c = std::exp(log_c[t]), e0 = exp_integral0(a, d);
      i0 = c * e0;
      i1 = c * (d * e0 - exp_integral1(a, d));
    } else {
      const double c = std::exp(log_c[t] - a * d);
      i0 = c * exp_integral0(-a, d);
      i1 = c * exp_integral1(-a, d);
    }
    j1 += i1;
    j2 += sign[t] * i0;
  }
  const double denominator =
      d * (1.0 + std::exp(-2.0 * k * h)) * (1.0 + std::exp(-2.0 * big_k * h));
  return {j1 / denominator, j2 / denominator};
}

double cosh_cosh_integral(double a, double b, double depth) {
  if (a < b) std::swap(a, b);
  const double h = depth;
  auto e_over = [h](double c) {  // (1 - e^{-2 c h}) / (2 c), -> h as c -> 0
    return c * h < 1e-9 ? h * (1.0 - c * h) : -std::expm1(-2.0 * c * h) / (2.0 * c);
  };
  const double numerator = e_over(a + b) + std::exp(-2.0 * b * h) * e_over(a - b);
  return 2.0 * numerator / ((1.0 + std::exp(-2.0 * a * h)) * (1.0 + std::exp(-2.0 * b * h)));
}

FrequencyGrid frequency_grid(const std::vector<LinearComponent>& components) {
  FrequencyGrid grid;
  if (components.empty()) return grid;
  double f_min = components[0].omega, min_gap = 0.0;
  std::vector<double> f;
  for (const auto& c : components) f.push_back(c.omega / (2.0 * std::numbers::pi));
  std::vector<double> sorted = f;
  std::sort(sorted.begin(), sorted.end());
  f_min = sorted.front();
  for (std::size_t i = 1; i < sorted.size(); ++i) {
    const double gap = sorted[i] - sorted[i - 1];
    if (gap > 1e-9 * sorted[i] && (min_gap == 0.0 || gap < min_gap)) min_gap = gap;
  }
  double df = min_gap > 0.0 ? std::min(min_gap, f_min) : f_min;
  // A lowest frequency slightly below the gap (rounding) still defines the same grid.
  if (min_gap > 0.0 && f_min < min_gap) {
    const double ratio = min_gap / f_min;
    if (std::abs(ratio - std::round(ratio)) < 1e-6) df = f_min;
  }
  for (std::size_t i = 0; i < f.size(); ++i) {
    const double bin = f[i] / df;
    const long long rounded = std::llround(bin);
    if (rounded < 1 || std::abs(bin - static_cast<double>(rounded)) > 1e-6) {
      fail("components[" + std::to_string(i) + "].omega [rad/s]", components[i].omega,
           "every frequency must be an integer multiple of one step df (here df = " +
               std::to_string(df) +
               " Hz) so that sum and difference frequencies fall on a uniform grid");
    }
    grid.bins.push_back(static_cast<int>(rounded));
    grid.max_bin = std::max(grid.max_bin, static_cast<int>(rounded));
  }
  grid.df_hz = df;
  return grid;
}

PairTable::PairTable(const std::vector<LinearComponent>& components, const std::vector<int>& bins,
                     double depth, double g) {
  // Unique frequencies (by bin) and directions.
  std::map<int, int> freq_of_bin;
  std::vector<double> omegas, ks;
  std::vector<double> dirs;
  freq_.resize(components.size());
  dir_.resize(components.size());
  for (std::size_t n = 0; n < components.size(); ++n) {
    auto [it, inserted] = freq_of_bin.emplace(bins[n], static_cast<int>(omegas.size()));
    if (inserted) {
      omegas.push_back(components[n].omega);
      ks.push_back(components[n].k);
    }
    freq_[n] = it->second;
    int d = -1;
    for (std::size_t j = 0; j < dirs.size(); ++j) {
      if (std::abs(dirs[j] - components[n].direction) < 1e-12) d = static_cast<int>(j);
    }
    if (d < 0) {
      d = static_cast<int>(dirs.size());
      dirs.push_back(components[n].direction);
    }
    dir_[n] = d;
  }
  n_freq_ = static_cast<int>(omegas.size());
  n_dir_ = static_cast<int>(dirs.size());
  // Frequencies must be non-decreasing in the component order for index(fa <= fb).
  std::vector<double> deltas;
  delta_.resize(static_cast<std::size_t>(n_dir_) * n_dir_);
  for (int i = 0; i < n_dir_; ++i) {
    for (int j = 0; j < n_dir_; ++j) {
      const double d = std::abs(dirs[i] - dirs[j]);
      int idx = -1;
      for (std::size_t q = 0; q < deltas.size(); ++q) {
        if (std::abs(deltas[q] - d) < 1e-12) idx = static_cast<int>(q);
      }
      if (idx < 0) {
        idx = static_cast<int>(deltas.size());
        deltas.push_back(d);
      }
      delta_[i * n_dir_ + j] = idx;
    }
  }
  n_delta_ = static_cast<int>(deltas.size());
  table_.resize(static_cast<std::size_t>(index(n_freq_ - 1, n_freq_ - 1) + 1) * n_delta_);
  for (int fa = 0; fa < n_freq_; ++fa) {
    poll_interrupt();
    for (int fb = fa; fb < n_freq_; ++fb) {
      for (int q = 0; q < n_delta_; ++q) {
        table_[index(fa, fb) * n_delta_ + q] = bound_pair_kernel(
            omegas[fb], ks[fb], deltas[q], omegas[fa], ks[fa], 0.0, depth, false, g);
      }
    }
  }
  self_.resize(n_freq_);
  for (int f = 0; f < n_freq_; ++f) {
    self_[f] = bound_pair_kernel(omegas[f], ks[f], 0.0, omegas[f], ks[f], 0.0, depth, true, g);
  }
}

double lattice_spacing(double wave_number, double radius) {
  constexpr int p = kLatticePoints;
  // Touchard polynomial T_p(z) = sum_k S(p, k) z^k (Stirling numbers of the second kind):
  // |d^p/dtheta^p e^{i phi(theta)}| <= T_p(z) when every derivative of phi is at most z.
  const double z = wave_number * radius + 1.0;
  double stirling[p + 1][p + 1] = {};
  stirling[0][0] = 1.0;
  for (int n = 1; n <= p; ++n) {
    for (int k = 1; k <= n; ++k) stirling[n][k] = k * stirling[n - 1][k] + stirling[n - 1][k - 1];
  }
  double touchard = 0.0, zk = 1.0;
  for (int k = 0; k <= p; ++k, zk *= z) touchard += stirling[p][k] * zk;
  // max over the central interval of prod |t - t_j| for p equispaced nodes of unit spacing:
  // at its midpoint, prod_{j=1}^{p/2} (j - 1/2)^2.
  double node_product = 1.0, factorial = 1.0;
  for (int j = 1; j <= p / 2; ++j) node_product *= (j - 0.5) * (j - 0.5);
  for (int j = 2; j <= p; ++j) factorial *= j;
  return std::pow(kLatticeTolerance * factorial / (node_product * touchard), 1.0 / p);
}

std::vector<LinearComponent> spurious_free_waves(const std::vector<LinearComponent>& components,
                                                 const FrequencyGrid& grid, const PairTable& table,
                                                 const Basin& basin_in, double g,
                                                 FreeWaveMerge merge, FreeWaveStats* stats) {
  const double depth = basin_in.depth, hinge_height = basin_in.hinge_height;
  const double h = depth, l = hinge_height;
  const std::size_t n_comp = components.size();
  for (std::size_t n = 0; n < n_comp; ++n) {
    if (!(std::cos(components[n].direction) > 1e-6)) {
      fail("components[" + std::to_string(n) + "].direction [rad]", components[n].direction,
           "a flap wavemaker needs |direction| < 90 deg");
    }
  }
  FreeWaveStats local_stats;
  FreeWaveStats& st = stats ? *stats : local_stats;
  st = FreeWaveStats{};
  const Basin basin{depth, hinge_height, 1.0, 1.0};
  // Per component: the paddle stroke per unit amplitude and the velocity-side coefficients
  // u_x = alpha C_k, v = beta C_k, w = gamma S_k (C, S the cosh and sinh depth profiles).
  std::vector<Complex> sigma(n_comp), alpha(n_comp), gamma(n_comp), amp(n_comp);
  std::vector<double> beta(n_comp), kx(n_comp), ky(n_comp);
  for (std::size_t n = 0; n < n_comp; ++n) {
    const auto& c = components[n];
    sigma[n] = flap_stroke_per_amplitude(c.k, c.direction, basin);
    const double cs = std::cos(c.direction), sn = std::sin(c.direction);
    alpha[n] = kI * g * c.k * c.k * cs * cs / c.omega;
    beta[n] = g * c.k * sn / c.omega;
    gamma[n] = -kI * g * c.k / c.omega;
    kx[n] = c.k * cs;
    ky[n] = c.k * sn;
    amp[n] = std::polar(c.amplitude, c.phase);
  }
  // Free-wave wave numbers and propagating-mode factors per bin (dense: bins up to 2 max).
  const int n_bins = 2 * grid.max_bin + 1;
  std::vector<double> free_k(n_bins, 0.0), mode_factor(n_bins, 0.0);
  for (int bin = 1; bin < n_bins; ++bin) {
    const double omega = 2.0 * std::numbers::pi * grid.df_hz * bin;
    free_k[bin] = wave_number(omega, depth, g);
    const double kh = free_k[bin] * h;
    mode_factor[bin] =
        (omega / g) * 2.0 / (std::tanh(kh) + (kh > 300.0 ? 0.0 : kh / std::pow(std::cosh(kh), 2)));
  }
  // The paddle integrals per (component frequency, bin), computed on first use:
  //   J1 = int_l^h ((s - l)/d) C_k(s) C_K(s) ds,  J2 = int_l^h (1/d) S_k(s) C_K(s) ds,
  // with s = z + h (the flap displacement is X(z) = S (1 + z/d) above the hinge, d = h - l),
  // in closed form (detail::paddle_integrals).
  const int n_freq = table.n_frequencies();
  std::vector<std::pair<double, double>> j_cache(static_cast<std::size_t>(n_freq) * n_bins,
                                                 {std::numeric_limits<double>::quiet_NaN(), 0.0});
  auto paddle_integrals = [&](int n, int bin) -> const std::pair<double, double>& {
    auto& slot = j_cache[static_cast<std::size_t>(table.frequency_index(n)) * n_bins + bin];
    if (!std::isnan(slot.first)) return slot;
    slot = detail::paddle_integrals(components[n].k, free_k[bin], h, l);
    return slot;
  };

  // The lattice: per bin, nodes theta_j = j spacing, j in [-half, half]; pair waves are
  // referred to the centre of the basin (x_c, y_c) before interpolation, so that the bound
  // holds over the radius R of the basin about it.
  const double x_c = 0.5 * basin_in.length, y_c = 0.5 * basin_in.width;
  const double radius = 0.5 * std::hypot(basin_in.length, basin_in.width);
  constexpr int p = kLatticePoints;
  static_assert(p == kFreeWaveStencil, "free_wave_pairs spreads onto stencils of p nodes");
  // Stencils must stay clear of grazing directions (the node waves are free waves of the field
  // and of the flap2 paddle correction); waves nearer grazing are kept exact.
  constexpr double kMaxNodeDirection = 1.4;  // [rad], 80 deg
  std::vector<double> spacing(n_bins, 0.0);
  std::vector<int> half(n_bins, 0);
  std::vector<std::vector<Complex>> nodes(n_bins);
  double lagrange_w[p];  // barycentric weights 1 / prod_{k != i} (i - k)
  for (int i = 0; i < p; ++i) {
    double prod = 1.0;
    for (int k = 0; k < p; ++k) {
      if (k != i) prod *= static_cast<double>(i - k);
    }
    lagrange_w[i] = 1.0 / prod;
  }
  double lattice_amplitude_sum = 0.0;

  struct Raw {
    int bin;
    long long ky_key;
    double k_y;
    Complex amplitude;
  };
  std::vector<Raw> raw;
  // Pair waves waiting to be spread onto their lattice, in the order they came (the lattice
  // sums are the same as spreading each at once): the amplitude a, the stencil coordinate u in
  // [p/2 - 1, p/2], the phase K . x_c and the stencil's first node.
  struct Pending {
    Complex a;
    double u, phase;
    Complex* out;
  };
  constexpr std::size_t kPendingBatch = 4096;
  std::vector<Pending> pending;
  pending.reserve(kPendingBatch);
  std::vector<double> pending_phase, pending_sin, pending_cos;
  auto spread_pending = [&] {
    const std::size_t np = pending.size();
    pending_phase.resize(np);
    pending_sin.resize(np);
    pending_cos.resize(np);
    for (std::size_t i = 0; i < np; ++i) pending_phase[i] = pending[i].phase;
    sincos_array(pending_phase, pending_sin, pending_cos);
    for (std::size_t q = 0; q < np; ++q) {
      const Pending& w = pending[q];
      // Referred to the centre: b = a e^{i K . x_c}.
      const Complex b = mul(w.a, Complex(pending_cos[q], pending_sin[q]));
      const double u = w.u;
      // L_i(u) = w_i prod_{k != i} (u - k), by prefix and suffix products (exact at a node).
      double prefix[p], suffix[p];
      prefix[0] = 1.0;
      suffix[p - 1] = 1.0;
      for (int i = 1; i < p; ++i) prefix[i] = prefix[i - 1] * (u - (i - 1));
      for (int i = p - 2; i >= 0; --i) suffix[i] = suffix[i + 1] * (u - (i + 1));
      for (int i = 0; i < p; ++i) {
        const double weight = lagrange_w[i] * prefix[i] * suffix[i];
        w.out[i] += Complex(b.real() * weight, b.imag() * weight);
      }
    }
    pending.clear();
  };
  // integral of the bound potential's depth profile against the mode's, per table entry (it
  // depends on the entry's |K| and on the bin, both fixed by the entry): sum and difference.
  std::vector<double> cc_sum(table.n_entries(), std::numeric_limits<double>::quiet_NaN());
  std::vector<double> cc_diff(table.n_entries(), std::numeric_limits<double>::quiet_NaN());
  auto add_wave = [&](int bin, double k_y, double bound_kx, const Complex& paddle_int,
                      const Complex& potential, double bound_k, double* cc,
                      const Complex& amp_product) {
    if (bin <= 0) return;
    const double big_k = free_k[bin];
    if (big_k * big_k <= k_y * k_y) return;  // cannot propagate: neglected
    const double k_x = std::sqrt(big_k * big_k - k_y * k_y);
    if (std::isnan(*cc)) *cc = cosh_cosh_integral(bound_k, big_k, h);
    const Complex bp = potential * (bound_kx * (*cc));
    const Complex remainder(paddle_int.real() + bp.imag(), paddle_int.imag() - bp.real());
    const Complex a = mul(remainder * (mode_factor[bin] * big_k / k_x), amp_product);
    ++st.pair_waves;
    const double abs_a = std::sqrt(std::norm(a));
    st.pair_amplitude_sum += abs_a;
    if (merge == FreeWaveMerge::kLattice) {
      if (spacing[bin] == 0.0) {
        spacing[bin] = lattice_spacing(big_k, radius);
        half[bin] = static_cast<int>(std::ceil(kMaxNodeDirection / spacing[bin]));
      }
      const double theta = std::atan2(k_y, k_x);
      const double t = theta / spacing[bin];
      // Nodes base .. base + p - 1 with t in the central interval [base + p/2 - 1, base + p/2].
      const int base = static_cast<int>(std::floor(t)) - (p / 2 - 1);
      if (base >= -half[bin] && base + p - 1 <= half[bin]) {
        auto& lattice = nodes[bin];
        if (lattice.empty()) lattice.assign(2 * half[bin] + 1, Complex(0.0, 0.0));
        // Spread when the batch is full (its phasors e^{i K . x_c} by one vector sincos).
        pending.push_back(
            Pending{a, t - base, k_x * x_c + k_y * y_c, lattice.data() + (base + half[bin])});
        if (pending.size() == kPendingBatch) spread_pending();
        ++st.lattice_waves;
        lattice_amplitude_sum += abs_a;
        return;
      }
    }
    raw.push_back(Raw{bin, std::llround(k_y * 1e9), k_y, a});
  };

  // The pair (n, m), n <= m: its sum wave and its difference wave, into add_wave.
  auto scalar_pair = [&](std::size_t m, std::size_t n) {
    {
      // hi = m (higher or equal frequency), lo = n.
      const std::size_t hi = m, lo = n;
      const bool same = hi == lo;
      const BoundPairKernel& kern = table.kernel(static_cast<int>(lo), static_cast<int>(hi));
      const std::size_t entry =
          static_cast<std::size_t>(table.entry_index(static_cast<int>(lo), static_cast<int>(hi)));
      // Paddle remainder terms -X u_x + X_y v + X_z w for (F from a, G from b), integrated
      // against C_K: sum uses F_a G_b, difference F_a conj(G_b) / conj(F_a) G_b.
      {
        const int bin = grid.bins[hi] + grid.bins[lo];
        auto fg = [&](std::size_t a, std::size_t b) {
          const auto [j1, j2] = paddle_integrals(static_cast<int>(b), bin);
          return mul(sigma[a], mul(Complex(-alpha[b].real(), ky[a] * beta[b] - alpha[b].imag()),
                                   Complex(j1, 0.0)) +
                                   gamma[b] * j2);
        };
        const Complex paddle = same ? 0.5 * fg(hi, hi) : 0.5 * (fg(hi, lo) + fg(lo, hi));
        add_wave(bin, ky[hi] + ky[lo], kx[hi] + kx[lo], paddle, kern.sum.potential,
                 kern.sum.wave_number, &cc_sum[entry], mul(amp[hi], amp[lo]));
      }
      if (!same) {
        const int bin = grid.bins[hi] - grid.bins[lo];
        if (bin > 0) {
          const auto [j1_lo, j2_lo] = paddle_integrals(static_cast<int>(lo), bin);
          const auto [j1_hi, j2_hi] = paddle_integrals(static_cast<int>(hi), bin);
          const Complex f_hi_g_lo =
              sigma[hi] * ((-std::conj(alpha[lo]) + kI * ky[hi] * beta[lo]) * j1_lo +
                           std::conj(gamma[lo]) * j2_lo);
          const Complex f_lo_g_hi =
              std::conj(sigma[lo]) *
              ((-alpha[hi] + std::conj(kI * ky[lo]) * beta[hi]) * j1_hi + gamma[hi] * j2_hi);
          add_wave(bin, ky[hi] - ky[lo], kx[hi] - kx[lo], 0.5 * (f_hi_g_lo + f_lo_g_hi),
                   kern.difference.potential, kern.difference.wave_number, &cc_diff[entry],
                   mul(amp[hi], std::conj(amp[lo])));
        }
      }
    }
  };

  // The components of each frequency index: [freq_first[f], freq_first[f + 1]), when they are
  // contiguous in the sorted order (else empty: the scalar loop only).
  const int n_freq_index = table.n_frequencies();
  std::vector<std::size_t> freq_first;
  for (std::size_t n = 0; n < n_comp; ++n) {
    const int f = table.frequency_index(static_cast<int>(n));
    if (f == static_cast<int>(freq_first.size())) {
      freq_first.push_back(n);
    } else if (f != static_cast<int>(freq_first.size()) - 1) {
      freq_first.clear();
      break;
    }
  }
  const bool kernel = merge == FreeWaveMerge::kLattice && simd_kernels_available() && n_comp > 0 &&
                      static_cast<int>(freq_first.size()) == n_freq_index;
  if (!kernel) {
    for (std::size_t m = 0; m < n_comp; ++m) {
      poll_interrupt();
      for (std::size_t n = 0; n <= m; ++n) scalar_pair(m, n);
    }
  } else {
    // detail::free_wave_pairs: the pairs of m with the components of each lower frequency,
    // the same operations in the same order (the lattices' sums too: the waves of a bin reach
    // its lattice in the order of (m, n)); the pairs within m's own frequency by scalar_pair.
    freq_first.push_back(n_comp);
    std::vector<double> soa[11];
    for (auto& v : soa) v.resize(n_comp);
    for (std::size_t n = 0; n < n_comp; ++n) {
      const double values[11] = {sigma[n].real(), sigma[n].imag(), alpha[n].real(), alpha[n].imag(),
                                 beta[n],         gamma[n].real(), gamma[n].imag(), kx[n],
                                 ky[n],           amp[n].real(),   amp[n].imag()};
      for (int q = 0; q < 11; ++q) soa[q][n] = values[q];
    }
    auto components_at = [&](std::size_t n) {
      return FreeWaveComponents{soa[0].data() + n, soa[1].data() + n, soa[2].data() + n,
                                soa[3].data() + n, soa[4].data() + n, soa[5].data() + n,
                                soa[6].data() + n, soa[7].data() + n, soa[8].data() + n,
                                soa[9].data() + n, soa[10].data() + n};
    };
    std::size_t widest = 0;
    for (int f = 0; f < n_freq_index; ++f)
      widest = std::max(widest, freq_first[f + 1] - freq_first[f]);
    std::vector<double> entry_values[FreeWavePairs::kEntryValues];
    for (auto& v : entry_values) v.resize(widest);
    const std::size_t lanes = (widest + 3) / 4 * 4;
    std::vector<signed char> kinds(2 * lanes);
    std::vector<double> out_values(8 * lanes);
    double* ov = out_values.data();
    const FreeWaveLists out{
        {kinds.data(), ov, ov + lanes, ov + 2 * lanes, ov + 3 * lanes},
        {kinds.data() + lanes, ov + 4 * lanes, ov + 5 * lanes, ov + 6 * lanes, ov + 7 * lanes}};
    // The bin's constants and lattice (computed on first use, as add_wave does).
    auto term_of = [&](int bin, std::size_t n_lo, std::size_t m) -> FreeWaveTerm {
      FreeWaveTerm t;
      t.big_k = free_k[bin];
      t.mode_factor = mode_factor[bin];
      const auto& jl = paddle_integrals(static_cast<int>(n_lo), bin);
      t.j1_lo = jl.first;
      t.j2_lo = jl.second;
      const auto& jh = paddle_integrals(static_cast<int>(m), bin);
      t.j1_hi = jh.first;
      t.j2_hi = jh.second;
      if (spacing[bin] == 0.0) {
        spacing[bin] = lattice_spacing(t.big_k, radius);
        half[bin] = static_cast<int>(std::ceil(kMaxNodeDirection / spacing[bin]));
      }
      t.spacing = spacing[bin];
      t.half = half[bin];
      auto& lattice = nodes[bin];
      if (lattice.empty()) lattice.assign(2 * half[bin] + 1, Complex(0.0, 0.0));
      t.nodes = reinterpret_cast<double*>(lattice.data());
      return t;
    };
    for (std::size_t m = 0; m < n_comp; ++m) {
      poll_interrupt();
      const int fm = table.frequency_index(static_cast<int>(m));
      for (int fa = 0; fa < fm; ++fa) {
        const std::size_t first = freq_first[fa], n_lo = freq_first[fa + 1] - first;
        const int bin_s = grid.bins[m] + grid.bins[first], bin_d = grid.bins[m] - grid.bins[first];
        const double k_s = free_k[bin_s], k_d = free_k[bin_d];
        for (std::size_t i = 0; i < n_lo; ++i) {
          const std::size_t n = first + i;
          const int e = table.entry_index(static_cast<int>(n), static_cast<int>(m));
          const BoundPairKernel& kern = table.entry(static_cast<std::size_t>(e));
          if (std::isnan(cc_sum[e])) cc_sum[e] = cosh_cosh_integral(kern.sum.wave_number, k_s, h);
          if (std::isnan(cc_diff[e])) {
            cc_diff[e] = cosh_cosh_integral(kern.difference.wave_number, k_d, h);
          }
          entry_values[0][i] = kern.sum.potential.real();
          entry_values[1][i] = kern.sum.potential.imag();
          entry_values[2][i] = cc_sum[e];
          entry_values[3][i] = kern.difference.potential.real();
          entry_values[4][i] = kern.difference.potential.imag();
          entry_values[5][i] = cc_diff[e];
        }
        FreeWavePairs in;
        in.lo = components_at(first);
        in.hi = components_at(m);
        for (std::size_t q = 0; q < FreeWavePairs::kEntryValues; ++q) {
          in.entry[q] = entry_values[q].data();
        }
        in.n_lo = n_lo;
        in.sum = term_of(bin_s, first, m);
        in.diff = term_of(bin_d, first, m);
        in.x_c = x_c;
        in.y_c = y_c;
        in.lagrange_w = lagrange_w;
        free_wave_pairs(in, out);
        for (std::size_t k = 0; k < n_lo; ++k) {
          for (int term = 0; term < 2; ++term) {
            const FreeWaveOut& o = term == 0 ? out.sum : out.diff;
            if (o.kind[k] == 0) continue;
            ++st.pair_waves;
            const double abs_a = o.abs_a[k];
            st.pair_amplitude_sum += abs_a;
            if (o.kind[k] == 1) {
              ++st.lattice_waves;
              lattice_amplitude_sum += abs_a;
            } else {
              const double k_y = o.k_y[k];
              raw.push_back(Raw{term == 0 ? bin_s : bin_d, std::llround(k_y * 1e9), k_y,
                                Complex(o.a_r[k], o.a_i[k])});
            }
          }
        }
      }
      for (std::size_t n = freq_first[fm]; n <= m; ++n) scalar_pair(m, n);
      // Those waves reach their lattices before the next m's.
      spread_pending();
    }
  }
  spread_pending();
  st.interpolation_bound = kLatticeTolerance * lattice_amplitude_sum;
  // The waves kept exact: merge those of equal frequency bin and transverse wave number (e.g.
  // all of them in a unidirectional sea without a lattice: one free wave per bin).
  std::sort(raw.begin(), raw.end(), [](const Raw& x, const Raw& y) {
    return x.bin != y.bin ? x.bin < y.bin : x.ky_key < y.ky_key;
  });
  std::vector<LinearComponent> out;
  std::size_t n_out = raw.size();
  for (const auto& lattice : nodes) n_out += lattice.size();
  out.reserve(n_out);
  auto emit = [&](int bin, double k_y, const Complex& total) {
    if (!(std::abs(total) > 0.0)) return;
    const double big_k = free_k[bin];
    LinearComponent c;
    c.omega = 2.0 * std::numbers::pi * grid.df_hz * bin;
    c.k = big_k;
    c.amplitude = std::abs(total);
    c.direction = std::atan2(k_y, std::sqrt(big_k * big_k - k_y * k_y));
    c.phase = std::arg(total);
    out.push_back(c);
  };
  for (std::size_t i = 0; i < raw.size();) {
    std::size_t j = i;
    Complex total(0.0, 0.0);
    while (j < raw.size() && raw[j].bin == raw[i].bin && raw[j].ky_key == raw[i].ky_key) {
      total += raw[j].amplitude;
      ++j;
    }
    emit(raw[i].bin, raw[i].k_y, total);
    i = j;
  }
  // The lattice waves: node j of bin b is the free wave of direction j spacing_b, its amplitude
  // referred back from the centre (times e^{-i K . x_c}).
  for (int bin = 1; bin < n_bins; ++bin) {
    const auto& lattice = nodes[bin];
    for (std::size_t j = 0; j < lattice.size(); ++j) {
      if (lattice[j] == Complex(0.0, 0.0)) continue;
      const double theta = (static_cast<double>(j) - half[bin]) * spacing[bin];
      const double k_x = free_k[bin] * std::cos(theta), k_y = free_k[bin] * std::sin(theta);
      emit(bin, k_y, lattice[j] * std::polar(1.0, -(k_x * x_c + k_y * y_c)));
    }
  }
  if (merge == FreeWaveMerge::kExact) return out;
  // Drop the smallest free waves while the sum of the dropped amplitudes stays below
  // kDroppedFreeAmplitude times the sum of all free-wave amplitudes (the bound on the free-wave
  // elevation anywhere): a strict bound on the relative elevation error at any point and time.
  // In a spread sea many lattice waves are tiny (tails of the spectrum), and each costs one
  // complex exponential per evaluation point.
  std::vector<std::size_t> order(out.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t x, std::size_t y) { return out[x].amplitude < out[y].amplitude; });
  double largest = 0.0;  // the sum of all amplitudes
  for (const auto& c : out) largest += c.amplitude;
  double dropped = 0.0;
  std::vector<char> keep(out.size(), 1);
  for (std::size_t i : order) {
    if (dropped + out[i].amplitude > kDroppedFreeAmplitude * largest) break;
    dropped += out[i].amplitude;
    keep[i] = 0;
  }
  st.truncation_bound = dropped;
  std::vector<LinearComponent> kept;
  kept.reserve(out.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (keep[i]) kept.push_back(out[i]);
  }
  out.swap(kept);
  return out;
}

}  // namespace detail
}  // namespace basintwin::waves
