// Flap wavemaker hinged at height l above the bed (flap draft d = h - l), linear theory
// (docs/waves.md; Biesel & Suquet 1951 for l = 0, Dean & Dalrymple 1991 section 6):
//   H / S = 4 sinh(kh) [sinh(kh) - (cosh(kh) - cosh(kl)) / (k d)] / (sinh(2kh) + 2kh),
// S the stroke at the still water level, H the far-field wave height (evanescent modes
// decayed). Oblique components of a segmented ("snake") wavemaker: the segment at y moves
// with the component's phase at y and a stroke reduced by cos(theta).
#pragma once

#include <complex>

#include "engine/waves/basin.hpp"
#include "engine/waves/linear_component.hpp"

namespace basintwin::waves {

// H / S [-] for wave number k [rad/m], depth h [m] and hinge height l [m] above the bed.
double flap_transfer_function(double k, double depth, double hinge_height);

// Complex stroke at the still water level, per unit complex elevation amplitude, of a
// component of wave number k and direction theta: the paddle displacement at y = 0 is
// Re[stroke_per_amplitude * a e^{i phase} e^{-i omega t}] (it leads the elevation at x = 0 by
// 90 degrees): i cos(theta) / (H/S).
std::complex<double> flap_stroke_per_amplitude(double k, double direction, const Basin& basin);

}  // namespace basintwin::waves
