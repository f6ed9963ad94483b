#include "engine/waves/record_components.hpp"

#include <unsupported/Eigen/FFT>

#include <cmath>
#include <complex>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "engine/waves/dispersion.hpp"

namespace basintwin::waves {
namespace {
std::string num(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}
void fail(const std::string& field, double v, const std::string& allowed) {
  throw std::invalid_argument("record." + field + " = " + num(v) + " is not allowed: " + allowed);
}
}  // namespace

void RecordComponentsOptions::validate() const {
  if (!std::isfinite(x)) fail("x", x, "a finite number [m]");
  if (!std::isfinite(y)) fail("y", y, "a finite number [m]");
  if (!(direction_deg > -90.0 && direction_deg < 90.0)) {
    fail("direction_deg", direction_deg, "-90 < direction_deg < 90");
  }
  if (!std::isfinite(start_time)) fail("start_time", start_time, "a finite number [s]");
  if (!(f_min_hz >= 0.0) || !std::isfinite(f_min_hz)) fail("f_min_hz", f_min_hz, ">= 0 Hz");
  if (!(f_max_hz > f_min_hz)) fail("f_max_hz", f_max_hz, "> f_min_hz (" + num(f_min_hz) + " Hz)");
  if (!(depth > 0.0) || !std::isfinite(depth)) fail("depth", depth, "> 0 m");
  if (!(gravity > 0.0) || !std::isfinite(gravity)) fail("gravity", gravity, "> 0 m/s^2");
}

std::vector<LinearComponent> components_from_record(std::span<const double> elevation, double dt,
                                                    const RecordComponentsOptions& options) {
  options.validate();
  const std::size_t n = elevation.size();
  if (n < 4) fail("samples", static_cast<double>(n), "at least 4 samples");
  if (!(dt > 0.0) || !std::isfinite(dt)) fail("dt", dt, "> 0 s");
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(elevation[i])) {
      fail("elevation[" + std::to_string(i) + "]", elevation[i],
           "a finite number (fill gaps in a measured record before turning it into components)");
    }
  }
  std::vector<double> x(elevation.begin(), elevation.end());
  std::vector<std::complex<double>> spectrum;
  Eigen::FFT<double> fft;
  fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  fft.fwd(spectrum, x);

  const double length = static_cast<double>(n) * dt;  // record length N dt [s]
  const double theta = options.direction_deg * std::numbers::pi / 180.0;
  const double along = options.x * std::cos(theta) + options.y * std::sin(theta);
  std::vector<LinearComponent> out;
  for (std::size_t j = 1; 2 * j < n; ++j) {  // 0 < j < N/2: no mean, no Nyquist bin
    const double f = static_cast<double>(j) / length;
    if (f < options.f_min_hz || f > options.f_max_hz) continue;
    LinearComponent c;
    c.omega = 2.0 * std::numbers::pi * f;
    c.k = wave_number(c.omega, options.depth, options.gravity);
    c.amplitude = 2.0 * std::abs(spectrum[j]) / static_cast<double>(n);
    c.direction = theta;
    c.phase = std::remainder(c.omega * options.start_time - std::arg(spectrum[j]) - c.k * along,
                             2.0 * std::numbers::pi);
    out.push_back(c);
  }
  return out;
}

}  // namespace basintwin::waves
