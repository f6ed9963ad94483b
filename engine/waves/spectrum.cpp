#include "engine/waves/spectrum.hpp"

#include <cmath>
#include <numbers>

#include "engine/waves/dispersion.hpp"
#include "engine/waves/validation.hpp"

namespace basintwin::waves {
namespace {

// Shape of S without alpha: g^2 (2 pi)^-4 f^-5 exp(-5/4 (fp/f)^4) gamma^r.
double shape(const JonswapSpectrum& s, double f) {
  if (!(f > 0.0)) return 0.0;
  const double fp = 1.0 / s.tp;
  const double sigma = f <= fp ? s.sigma_a : s.sigma_b;
  const double r = std::exp(-(f - fp) * (f - fp) / (2.0 * sigma * sigma * fp * fp));
  const double two_pi = 2.0 * std::numbers::pi;
  const double u = fp / f;
  return kGravity * kGravity / std::pow(two_pi, 4) * std::pow(f, -5.0) *
         std::exp(-1.25 * u * u * u * u) * std::pow(s.gamma, r);
}

// Integral of the shape over f in (0, inf), with f = fp / u: df = fp / u^2 du, so the
// integrand becomes smooth (u^3 near 0, exp(-1.25 u^4) for large u). Composite Simpson over
// u in [0, 4] (exp(-1.25 * 256) underflows), 8000 intervals: the peak enhancement (relative
// width 0.07) is resolved by ~140 intervals.
double shape_integral(const JonswapSpectrum& s) {
  const double fp = 1.0 / s.tp;
  constexpr int kIntervals = 8000;
  constexpr double kUMax = 4.0;
  const double du = kUMax / kIntervals;
  auto integrand = [&](double u) {
    if (u <= 0.0) return 0.0;
    return shape(s, fp / u) * fp / (u * u);
  };
  double sum = integrand(0.0) + integrand(kUMax);
  for (int i = 1; i < kIntervals; ++i) sum += (i % 2 ? 4.0 : 2.0) * integrand(i * du);
  return sum * du / 3.0;
}

}  // namespace

void JonswapSpectrum::validate() const {
  detail::require_positive("hs [m]", hs);
  detail::require_positive("tp [s]", tp);
  detail::require_range("gamma [-]", gamma, 1.0, 20.0, false, false);
  detail::require_range("sigma_a [-]", sigma_a, 0.0, 1.0, true, true);
  detail::require_range("sigma_b [-]", sigma_b, 0.0, 1.0, true, true);
}

double JonswapSpectrum::alpha() const {
  validate();
  const double m0_target = hs * hs / 16.0;
  return m0_target / shape_integral(*this);
}

double JonswapSpectrum::density(double f_hz) const { return density(f_hz, alpha()); }

double JonswapSpectrum::density(double f_hz, double alpha) const {
  return alpha * shape(*this, f_hz);
}

double JonswapSpectrum::m0() const { return alpha() * shape_integral(*this); }

}  // namespace basintwin::waves
