#include "engine/waves/kinematics.hpp"

namespace basintwin::waves {

KinematicsSample WaveKinematics::sample(const Eigen::Vector3d& p, double t) const {
  KinematicsSample s;
  s.elevation = elevation(p.x(), p.y(), t);
  s.wet = p.z() <= s.elevation;
  s.velocity = velocity(p, t);
  s.acceleration = acceleration(p, t);
  s.dynamic_pressure = dynamic_pressure(p, t);
  return s;
}

}  // namespace basintwin::waves
