#include "engine/cases/derived.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "engine/waves/dispersion.hpp"

namespace basintwin::cases {
namespace {

// Miche (1944): limiting steepness H/L = 0.142 tanh(kh).
constexpr double kMicheSteepness = 0.142;

double miche_height(double period, double depth) {
  const double k = waves::wave_number(2.0 * std::numbers::pi / period, depth);
  return kMicheSteepness * (2.0 * std::numbers::pi / k) * std::tanh(k * depth);
}

}  // namespace

DerivedQuantities derive(const CaseSpec& spec) {
  DerivedQuantities d;
  const WaveSpec& w = spec.wave;
  double hs = 0.0;
  if (w.type == WaveType::kFocused) {
    d.eta_peak = w.focus_amplitude;
    d.period = w.tp;
    hs = w.hs;
  } else if (w.type == WaveType::kRegular) {
    d.eta_peak = 0.5 * w.height;
    d.period = w.period;
    hs = w.height;
  } else if (w.type == WaveType::kComponents && !w.components.empty()) {
    // User components: the largest one sets the period, the linear crest bound is the sum of
    // the amplitudes, Hs = 4 sqrt(m0) with m0 = sum a^2 / 2.
    const WaveComponentSpec* largest = &w.components.front();
    double m0 = 0.0;
    for (const auto& k : w.components) {
      d.eta_peak += k.amplitude;
      m0 += 0.5 * k.amplitude * k.amplitude;
      if (k.amplitude > largest->amplitude) largest = &k;
    }
    d.period = 2.0 * std::numbers::pi / largest->omega;
    hs = 4.0 * std::sqrt(m0);
  } else {
    return d;
  }
  const double omega = 2.0 * std::numbers::pi / d.period;
  const double h = spec.basin.depth;
  d.kp_deep = waves::deep_water_wave_number(omega);
  d.kp_finite = waves::wave_number(omega, h);
  d.kp_eta_peak = d.kp_deep * d.eta_peak;
  d.kp_h = d.kp_deep * h;
  d.lp_deep = 2.0 * std::numbers::pi / d.kp_deep;
  d.lp_finite = 2.0 * std::numbers::pi / d.kp_finite;
  d.steepness = hs / d.lp_deep;
  d.steepness_finite = hs / d.lp_finite;
  return d;
}

int minimum_frequency_count(double f_min_hz, double f_max_hz, double duration) {
  // n components span (n - 1) df = band; 1/df >= duration  <=>  n >= band * duration + 1.
  return static_cast<int>(std::ceil((f_max_hz - f_min_hz) * duration - 1e-9)) + 1;
}

int default_frequency_count(double f_min_hz, double f_max_hz, double duration) {
  const int twice = minimum_frequency_count(f_min_hz, f_max_hz, 2.0 * duration);
  if (twice <= kMaxFrequencies) return twice;
  return std::max(kMaxFrequencies, minimum_frequency_count(f_min_hz, f_max_hz, duration));
}

double default_f_min_hz(double tp) { return 0.5 * (1.0 / tp); }

double default_f_max_hz(double tp) { return 2.5 * (1.0 / tp); }

int default_direction_count(double spreading_deg) { return spreading_deg > 0.0 ? 15 : 1; }

double breaking_focus_amplitude(double tp, double depth) { return 0.5 * miche_height(tp, depth); }

double breaking_height(double period, double depth) { return miche_height(period, depth); }

}  // namespace basintwin::cases
