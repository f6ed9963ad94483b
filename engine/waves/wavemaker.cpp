#include "engine/waves/wavemaker.hpp"

#include <cmath>

#include "engine/waves/validation.hpp"

namespace basintwin::waves {

double flap_transfer_function(double k, double depth, double hinge_height) {
  detail::require_positive("k [rad/m]", k);
  detail::require_positive("depth [m]", depth);
  detail::require_range("hinge_height [m]", hinge_height, 0.0, depth, false, true);
  const double kh = k * depth;
  const double kd = k * (depth - hinge_height);
  const double kl = k * hinge_height;
  if (kh > 300.0) {
    // Deep water: divide numerator and denominator by e^{2kh}/4 to avoid overflow.
    // sinh^2 -> e^{2kh}/4, sinh cosh -> e^{2kh}/4, cosh(kl) sinh(kh) / e^{2kh} -> 0.
    const double bracket = 1.0 - 1.0 / kd;  // [sinh - cosh/(kd)] sinh / (e^{2kh}/4)
    return 4.0 * bracket / 2.0;
  }
  const double numerator =
      4.0 * std::sinh(kh) * (std::sinh(kh) - (std::cosh(kh) - std::cosh(kl)) / kd);
  return numerator / (std::sinh(2.0 * kh) + 2.0 * kh);
}

std::complex<double> flap_stroke_per_amplitude(double k, double direction, const Basin& basin) {
  const double ratio = flap_transfer_function(k, basin.depth, basin.hinge_height);
  return std::complex<double>(0.0, std::cos(direction) / ratio);
}

}  // namespace basintwin::waves
