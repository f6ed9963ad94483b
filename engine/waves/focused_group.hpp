// Linear wave components of the runs: the NewWave focused group of a JONSWAP spectrum with
// wrapped-normal directional spreading, and regular waves (docs/waves.md).
#pragma once

#include <vector>

#include "engine/waves/basin.hpp"
#include "engine/waves/linear_component.hpp"

namespace basintwin::waves {

// NewWave focused group: a_nj = A S(f_n) D_j / sum_n S(f_n) (sum_j D_j = 1), phases
// phi_nj = omega_n t0 - k_n (x0 cos theta_j + y0 sin theta_j) + psi, so that every crest
// meets at (x0, y0, t0) with elevation A (psi = 0) or -A (psi = 180 deg).
// The frequencies are integer multiples of one step df: f_n = (i0 + n) df with
// df = (f_max - f_min) / (n_frequencies - 1) and i0 = round(f_min / df), i.e. the band is
// shifted by less than df / 2 so that all sum and difference frequencies fall on the same
// uniform grid (what makes the per-time-step cost O(number of bins), see wave_field.hpp).
// The group repeats with period 1 / df: choose n_frequencies so that repeat_period() is
// longer than the run (measured from the focus time both ways).
struct FocusedGroupParams {
  double hs = 0.0;                  // JONSWAP significant wave height [m], > 0
  double tp = 0.0;                  // JONSWAP peak period [s], > 0
  double gamma = 3.3;               // JONSWAP peak enhancement [-], [1, 20]
  double focus_amplitude = 0.0;     // A: linear focus amplitude [m], > 0
  double focus_x = 0.0;             // x0 [m]
  double focus_y = 0.0;             // y0 [m]
  double focus_time = 0.0;          // t0 [s]
  double phase_shift_deg = 0.0;     // psi [deg]: 0 crest, 180 trough focused; any finite value
  double spreading_deg = 0.0;       // sigma_theta of the wrapped normal D(theta) [deg], [0, 90)
  double mean_direction_deg = 0.0;  // mean direction [deg] from +x toward +y, (-90, 90)
  double f_min_hz = 0.0;            // lowest component frequency [Hz], > 0
  double f_max_hz = 0.0;            // highest component frequency [Hz], > f_min_hz
  int n_frequencies = 0;            // number of frequencies, [2, 4096]
  // Number of directions [1, 181]: 1 when spreading_deg = 0 (unidirectional); >= 3 when
  // spread. Directions are uniform over mean +- min(3 sigma_theta, 85 deg); D is normalised
  // on that truncated range.
  int n_directions = 1;

  // Throws std::invalid_argument naming the field, its value and the allowed range.
  void validate() const;
  // The frequency step df [Hz] and the repeat period 1 / df [s] of the discretised group.
  double frequency_step_hz() const;
  double repeat_period() const { return 1.0 / frequency_step_hz(); }
};

// The n_frequencies x n_directions components (frequency-major order). Validates the
// parameters and the basin (std::invalid_argument).
std::vector<LinearComponent> focused_group_components(const FocusedGroupParams& params,
                                                      const Basin& basin);

// A regular wave of height H = wave_height [m] (amplitude H / 2) and period [s] travelling in
// direction_deg; its crest passes x = y = 0 at t = 0 when phase_shift_deg = 0.
std::vector<LinearComponent> regular_wave_components(double wave_height, double period,
                                                     double direction_deg, double phase_shift_deg,
                                                     const Basin& basin);

// Wrapped-normal directional weights D_j (sum 1) at the directions theta_j [rad] returned in
// directions; a single weight 1 at the mean when spreading_deg = 0.
std::vector<double> wrapped_normal_weights(double mean_direction_deg, double spreading_deg,
                                           int n_directions, std::vector<double>* directions);

}  // namespace basintwin::waves
