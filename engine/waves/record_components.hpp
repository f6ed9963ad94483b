// A measured elevation record at one point turned into linear wave components, so that a
// measured wave can be reproduced by the engine (docs/drivers.md, "User wave components").
//
// The record eta_n, n = 0 .. N-1, sampled every dt from run time t0, is expanded by its
// discrete Fourier transform X_j = sum_n eta_n exp(-2 pi i j n / N): for 0 < j < N/2
//   eta(t) = sum_j a_j cos(omega_j (t - t0) + arg X_j),  a_j = 2 |X_j| / N,  omega_j = 2 pi j / (N
//   dt),
// which reproduces the record exactly at its samples (the mean and, for even N, the Nyquist
// bin aside) and repeats with period N dt. In the engine's convention (linear_component.hpp)
// each bin is a component travelling in the given direction with phase
//   phi_j = omega_j t0 - arg X_j - k_j (x0 cos theta + y0 sin theta),
// k_j from the linear dispersion relation of the basin depth. The frequencies are the
// multiples j / (N dt) of one step, as the wave field needs (wave_field.hpp).
//
// Limits: a record at one point cannot tell directions apart (one direction is assumed), and
// a measured record also holds the bound second-order waves of its own components: keep the
// band to the linear (first-order) range when second order is added on top.
#pragma once

#include <limits>
#include <span>
#include <vector>

#include "engine/waves/linear_component.hpp"

namespace basintwin::waves {

struct RecordComponentsOptions {
  double x = 0.0;              // x0 of the record's point [m]
  double y = 0.0;              // y0 [m]
  double direction_deg = 0.0;  // assumed propagation direction theta [deg], (-90, 90)
  double start_time = 0.0;     // run time t0 of the first sample [s]
  // Band of the kept bins [Hz]: f_min_hz <= f_j <= f_max_hz (0 < f_j < Nyquist always).
  double f_min_hz = 0.0;
  double f_max_hz = std::numeric_limits<double>::infinity();
  double depth = 3.0;     // still water depth h [m], > 0
  double gravity = 9.81;  // g [m/s^2]
  // Throws std::invalid_argument naming the field, its value and the allowed range.
  void validate() const;
};

// Components of the record (one per kept bin, in increasing frequency). Throws
// std::invalid_argument for fewer than 4 samples, dt <= 0, a non-finite sample (a gap: fill it
// first) or invalid options.
std::vector<LinearComponent> components_from_record(std::span<const double> elevation, double dt,
                                                    const RecordComponentsOptions& options);

}  // namespace basintwin::waves
