#include "engine/waves/dispersion.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace basintwin::waves {
namespace {

void require_positive(const char* name, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    std::ostringstream msg;
    msg << name << " = " << value << " is not allowed: it must be finite and > 0";
    throw std::invalid_argument(msg.str());
  }
}

void require_non_negative(const char* name, double value) {
  if (!(value >= 0.0) || !std::isfinite(value)) {
    std::ostringstream msg;
    msg << name << " = " << value << " is not allowed: it must be finite and >= 0";
    throw std::invalid_argument(msg.str());
  }
}

}  // namespace

double wave_number(double omega, double depth, double g) {
  require_non_negative("omega [rad/s]", omega);
  require_positive("depth [m]", depth);
  require_positive("g [m/s^2]", g);
  if (omega == 0.0) return 0.0;

  // Solve F(x) = x tanh(x) - y = 0 for x = k h, with y = omega^2 h / g.
  const double y = omega * omega * depth / g;
  // Starting guess: Eckart-type blend, within a few percent everywhere, so that Newton
  // converges quadratically in a handful of steps from both shallow and deep water.
  double x = y >= 1.0 ? y : std::sqrt(y) * (1.0 + y / 6.0);
  for (int iter = 0; iter < 50; ++iter) {
    const double t = std::tanh(x);
    const double f = x * t - y;
    const double df = t + x * (1.0 - t * t);
    const double step = f / df;
    x -= step;
    if (std::abs(step) <= 4.0 * std::numeric_limits<double>::epsilon() * x) break;
  }
  return x / depth;
}

double angular_frequency(double k, double depth, double g) {
  require_non_negative("k [rad/m]", k);
  require_positive("depth [m]", depth);
  return std::sqrt(g * k * std::tanh(k * depth));
}

double phase_speed(double k, double depth, double g) {
  require_non_negative("k [rad/m]", k);
  require_positive("depth [m]", depth);
  if (k == 0.0) return std::sqrt(g * depth);
  return angular_frequency(k, depth, g) / k;
}

double group_speed(double k, double depth, double g) {
  require_non_negative("k [rad/m]", k);
  require_positive("depth [m]", depth);
  if (k == 0.0) return std::sqrt(g * depth);
  const double kh2 = 2.0 * k * depth;
  // For large kh, 2kh / sinh(2kh) underflows harmlessly to 0 (deep water: cg = c/2).
  const double ratio = kh2 > 700.0 ? 0.0 : kh2 / std::sinh(kh2);
  return 0.5 * phase_speed(k, depth, g) * (1.0 + ratio);
}

double deep_water_wave_number(double omega, double g) {
  require_non_negative("omega [rad/s]", omega);
  return omega * omega / g;
}

}  // namespace basintwin::waves
