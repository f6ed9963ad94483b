// The water a mooring line lives in: density, gravity and the flow field. The flow comes in
// through two std::functions so that the mooring knows nothing of the wave model (a habit:
// kinematics behind a narrow interface); empty functions mean still water.
#pragma once

#include <Eigen/Core>
#include <functional>

namespace basintwin::mooring {

// Water particle kinematics at a point p [m] (basin frame, docs/conventions.md) and time t [s].
struct WaterKinematics {
  // Flow velocity u(p, t) [m/s]; empty = still water.
  std::function<Eigen::Vector3d(const Eigen::Vector3d& p, double t)> velocity;
  // Flow acceleration du/dt(p, t) [m/s^2]; empty = zero.
  std::function<Eigen::Vector3d(const Eigen::Vector3d& p, double t)> acceleration;
};

struct Environment {
  double water_density =
      1000.0;             // rho [kg/m^3]; 0 runs a line "in air" (no buoyancy, no fluid loads)
  double gravity = 9.81;  // g [m/s^2], acting along -z (docs/waves.md)
  WaterKinematics water;  // still water by default
};

}  // namespace basintwin::mooring
