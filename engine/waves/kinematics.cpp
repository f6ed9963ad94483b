#include "engine/waves/kinematics.hpp"

#include <stdexcept>
#include <string>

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

std::unique_ptr<PointTrack> WaveKinematics::track(std::size_t) const { return nullptr; }

void WaveKinematics::sample_tracked(std::span<const Eigen::Vector3d> points, double t, PointTrack*,
                                    std::span<KinematicsSample> out) const {
  if (out.size() != points.size()) {
    throw std::invalid_argument("sample_tracked: " + std::to_string(out.size()) + " outputs for " +
                                std::to_string(points.size()) + " points");
  }
  for (std::size_t i = 0; i < points.size(); ++i) out[i] = sample(points[i], t);
}

}  // namespace basintwin::waves
