// Second-order wave theory in finite depth (Sharma & Dean 1981; the form used by OpenFAST
// HydroDyn waves2 / SeaState): bound sum- and difference-frequency waves of every pair of
// directional components, and the spurious free waves of a first-order flap wavemaker.
//
// Convention: the linear field is Re sum_n z_n e^{-i omega_n t}, z_n = a_n e^{i(k_n.x + phi_n)}.
// The second-order field of an unordered pair {n, m} (n of the higher or equal frequency) is
//   Re[ K+ z_n z_m e^{-i (omega_n + omega_m) t} ] + Re[ K- z_n conj(z_m) e^{-i (omega_n - omega_m)
//   t} ]
// for the elevation (K = eta) and the velocity potential at the surface (K = potential, the
// potential below being  potential * cosh(|K| (z + h)) / cosh(|K| h), K the pair's wave vector
// k_n +- k_m). A component with itself (same_component) has only the sum term (its
// difference term is a constant mean level: dropped, the basin's mean level is fixed).
#pragma once

#include <complex>
#include <vector>

#include "engine/waves/basin.hpp"
#include "engine/waves/dispersion.hpp"
#include "engine/waves/linear_component.hpp"

namespace basintwin::waves {

struct SecondOrderTerm {
  std::complex<double> eta;        // elevation transfer function [1/m]
  std::complex<double> potential;  // surface velocity potential transfer function [1/s]
  double wave_number = 0.0;        // |K| of the pair term [rad/m]
};

struct BoundPairKernel {
  SecondOrderTerm sum;         // at omega_n + omega_m, wave vector k_n + k_m
  SecondOrderTerm difference;  // at omega_n - omega_m, wave vector k_n - k_m (zero if same)
};

// Combined kernel of the unordered pair (n, m); omega_n >= omega_m expected (the difference
// term is written for n the higher frequency). Directions in radians; only their difference
// matters. k must be on the dispersion relation of depth.
BoundPairKernel bound_pair_kernel(double omega_n, double k_n, double theta_n, double omega_m,
                                  double k_m, double theta_m, double depth, bool same_component,
                                  double g = kGravity);

// Spurious free waves of a first-order flap (snake) wavemaker at x = 0 for the given
// components (docs/waves.md, leading-order model): for every pair and for sum and
// difference, the second-order paddle condition about the mean paddle position leaves the
// remainder  -X1 du1/dx + dX1/dy v1 + dX1/dz w1 - u_bound  that the paddle cannot supply; its
// projection on the propagating mode of frequency Omega and transverse wave number
// K_y = k_ny +- k_my is released as a free wave
//   a_f = (Omega/g) 4 cosh(K h) / (sinh 2Kh + 2Kh) (K / K_x) integral_{-h}^{0} R cosh K(h+z) dz,
// K from the linear dispersion relation at Omega, K_x = sqrt(K^2 - K_y^2). Neglected: the
// evanescent modes of the first-order paddle field; free waves that cannot propagate
// (K < |K_y|); zero-frequency terms. The waves of one frequency bin are merged onto a direction
// lattice with a bounded error over the basin, then the smallest are truncated (bounded); see
// docs/waves.md.
// Requires the frequencies on a uniform grid (see WaveField) and |direction| < 90 deg.
std::vector<LinearComponent> spurious_free_waves(const std::vector<LinearComponent>& components,
                                                 const Basin& basin, double g = kGravity);

}  // namespace basintwin::waves
