// Synthetic records for the analysis tests and benchmarks (header only, not part of the
// library): a linear focused group with the engine's phase convention and its analytic
// harmonic pieces.
//
// L_psi(t) = Re Z_psi(t), Z_psi(t) = sum_n a_n exp(i(-omega_n (t - t0) + psi)) is the record at
// the focus point of a group whose components are cos(k x - omega t + phi_n + psi)
// (docs/conventions.md): the record of phase psi lags by psi. With Z = Z_0, the products split
// exactly:
//   L^2 = |Z|^2 / 2 (difference frequencies)   + Re(Z^2) / 2 (sum frequencies)
//   L^3 = 3/4 |Z|^2 Re Z (first-harmonic band) + Re(Z^3) / 4 (third harmonic)
#pragma once

#include <cmath>
#include <complex>
#include <cstddef>
#include <numbers>
#include <vector>

namespace basintwin::analysis::testing {

struct Group {
  std::vector<double> frequency_hz;  // component frequencies [Hz]
  std::vector<double> amplitude;     // component amplitudes a_n
  double focus_time = 0.0;           // t0 [s]
};

// Gaussian-shaped spectrum around fp with standard deviation sigma (both [Hz]) on components
// f = f_lo + j df (j = 0 .. while f <= f_hi), scaled so that the focus amplitude sum a_n = A.
inline Group gaussian_group(double fp, double sigma, double f_lo, double f_hi, double df,
                            double focus_amplitude, double focus_time) {
  Group g;
  g.focus_time = focus_time;
  double sum = 0.0;
  for (double f = f_lo; f <= f_hi + 1e-12; f += df) {
    g.frequency_hz.push_back(f);
    const double a = std::exp(-0.5 * (f - fp) * (f - fp) / (sigma * sigma));
    g.amplitude.push_back(a);
    sum += a;
  }
  for (auto& a : g.amplitude) a *= focus_amplitude / sum;
  return g;
}

// Z_psi at the sample times t_j = t_start + j dt (psi in degrees).
inline std::vector<std::complex<double>> analytic_record(const Group& g, double psi_deg,
                                                         std::size_t n, double dt,
                                                         double t_start = 0.0) {
  std::vector<std::complex<double>> z(n);
  const double psi = psi_deg * std::numbers::pi / 180.0;
  for (std::size_t c = 0; c < g.frequency_hz.size(); ++c) {
    const double omega = 2.0 * std::numbers::pi * g.frequency_hz[c];
    for (std::size_t j = 0; j < n; ++j) {
      const double t = t_start + static_cast<double>(j) * dt;
      z[j] += g.amplitude[c] * std::polar(1.0, -omega * (t - g.focus_time) + psi);
    }
  }
  return z;
}

// X = mean + L + alpha L^2 + beta L^3 + gamma |L| L, sample by sample.
inline std::vector<double> weakly_nonlinear(const std::vector<std::complex<double>>& z, double mean,
                                            double alpha, double beta, double gamma = 0.0) {
  std::vector<double> x(z.size());
  for (std::size_t j = 0; j < z.size(); ++j) {
    const double l = z[j].real();
    x[j] = mean + l + alpha * l * l + beta * l * l * l + gamma * std::abs(l) * l;
  }
  return x;
}

}  // namespace basintwin::analysis::testing
