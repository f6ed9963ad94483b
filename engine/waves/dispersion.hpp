// Linear dispersion relation of surface gravity waves in finite depth,
//   omega^2 = g k tanh(k h),
// solved for the wave number k by Newton's method to machine precision.
#pragma once

namespace basintwin::waves {

// Standard gravity used throughout the engine [m/s^2] (docs/waves.md).
inline constexpr double kGravity = 9.81;

// Wave number k [rad/m] of angular frequency omega [rad/s] in depth h [m].
// omega = 0 gives k = 0. Requires omega >= 0 and h > 0 (throws std::invalid_argument
// naming the argument otherwise).
double wave_number(double omega, double depth, double g = kGravity);

// Angular frequency omega [rad/s] of wave number k [rad/m] in depth h [m].
double angular_frequency(double k, double depth, double g = kGravity);

// Phase speed omega / k [m/s]; the shallow-water limit sqrt(g h) at k = 0.
double phase_speed(double k, double depth, double g = kGravity);

// Group speed d omega / d k = c/2 (1 + 2 k h / sinh(2 k h)) [m/s].
double group_speed(double k, double depth, double g = kGravity);

// Deep-water wave number omega^2 / g [rad/m].
double deep_water_wave_number(double omega, double g = kGravity);

}  // namespace basintwin::waves
