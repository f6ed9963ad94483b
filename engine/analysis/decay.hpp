// Decay-test analysis (docs/analysis.md; the reference paper section 4.5): peaks about the
// mean, the damping ratio of every half cycle from its logarithmic decrement against the mean
// amplitude of its two peaks, a linear fit zeta = z0 + z1 * amplitude, and the damped and
// natural periods.
//
// Half cycle between peaks p_i and p_{i+1} (opposite signs, about the mean):
//   delta = ln(|p_i| / |p_{i+1}|),  zeta = delta / sqrt(pi^2 + delta^2)
// (exact for linear viscous damping: the full-cycle decrement is 2 delta). For quadratic
// damping c |v| v the energy-equivalent ratio is zeta = (4 / (3 pi)) c X at amplitude X, so a
// linear-plus-quadratic oscillator gives z1 = 4 c / (3 pi).
#pragma once

#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace basintwin::analysis {

struct DecayOptions {
  // Equilibrium the peaks are measured from [unit of the record]; NaN: the record's mean
  // (after the optional filter).
  double equilibrium = std::numeric_limits<double>::quiet_NaN();

  // Optional zero-phase band-pass before peak picking [Hz] (both 0: no filter), e.g. to remove
  // coupling with another degree of freedom. low 0 keeps the mean. The record is filtered as
  // its mirror extension [x, reversed x], so the jump between the held start and the quiet
  // end does not make the filter ring; drop the first peak or two (skip_peaks) all the same.
  double band_low_hz = 0.0;
  double band_high_hz = 0.0;
  // Raised-cosine transition of the band-pass [Hz].
  double band_transition_hz = 0.0;

  // Peaks below this fraction of the largest |peak| are noise and end the analysis [-]; it is
  // also the hysteresis band of the zero-crossing detection. Must be in (0, 1).
  double min_peak_fraction = 0.02;

  // Peaks to drop at the start (the release transient) [-].
  std::size_t skip_peaks = 0;

  void validate() const;
};

struct DecayPeak {
  double time = 0.0;   // [s], refined by a parabola through the three samples around it
  double value = 0.0;  // about the equilibrium (signed)
};
struct DecayHalfCycle {
  double amplitude = 0.0;          // (|p_i| + |p_{i+1}|) / 2
  double damping_ratio = 0.0;      // zeta [-]
  double start_time = 0.0;         // time of p_i [s]
  bool from_positive_peak = true;  // sign of p_i (the paper separates positive and negative)
};
struct DecayResult {
  bool ok = false;
  std::string message;  // why not ok
  double equilibrium = 0.0;
  std::vector<DecayPeak> peaks;
  std::vector<DecayHalfCycle> half_cycles;
  double zeta_intercept = 0.0;      // z0 [-] of zeta = z0 + z1 * amplitude
  double zeta_slope = 0.0;          // z1 [1 / unit of the record]
  double mean_damping_ratio = 0.0;  // mean zeta over the half cycles [-]
  double damped_period = 0.0;       // 2 x mean time between successive peaks [s]
  double natural_period = 0.0;      // damped_period * sqrt(1 - mean_zeta^2) [s]
};
// Returns ok = false with a message for records with fewer than three usable peaks; throws
// std::invalid_argument for bad options, dt <= 0 or NaN samples.
DecayResult analyse_decay(std::span<const double> x, double dt, const DecayOptions& options = {});

}  // namespace basintwin::analysis
