// One linear (first-order) wave component of a directional sea.
#pragma once

namespace basintwin::waves {

// Its elevation is  amplitude * cos(k (x cos(direction) + y sin(direction)) - omega t + phase).
// The same type describes the spurious free waves that a first-order paddle releases (they
// are linear waves at second-order frequencies), see second_order.hpp.
struct LinearComponent {
  double omega = 0.0;      // angular frequency [rad/s]
  double k = 0.0;          // wave number [rad/m], on the dispersion relation of the basin depth
  double amplitude = 0.0;  // [m], >= 0
  double direction = 0.0;  // propagation direction [rad] from +x toward +y
  double phase = 0.0;      // [rad]
};

}  // namespace basintwin::waves
