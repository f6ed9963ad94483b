// The narrow wave-kinematics interface used by the floater (Morison strips, Froude-Krylov
// pressure) and the mooring code. They never know which wave model is behind it.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <span>

namespace basintwin::waves {

// Everything a load model needs at one point and time, in one call.
struct KinematicsSample {
  double elevation = 0.0;                                  // eta at (x, y) [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      // [m/s]
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  // local du/dt [m/s^2]
  double dynamic_pressure = 0.0;                           // [Pa]
  bool wet = false;  // false when the point is above the instantaneous free surface
};

// A caller's state for points that are sampled again and again while they move a little (a
// floater's strips from one kinematics node to the next), made by WaveKinematics::track: a
// model may carry per-point work from one call of sample_tracked to the next.
class PointTrack {
 public:
  virtual ~PointTrack() = default;
};

class WaveKinematics {
 public:
  virtual ~WaveKinematics() = default;
  // Free-surface elevation eta(x, y, t) [m] above the still water level.
  virtual double elevation(double x, double y, double t) const = 0;
  // Fluid velocity at p = (x, y, z) [m/s]; zero above the free surface.
  virtual Eigen::Vector3d velocity(const Eigen::Vector3d& p, double t) const = 0;
  // Local (Eulerian) fluid acceleration du/dt at p [m/s^2]; zero above the free surface.
  virtual Eigen::Vector3d acceleration(const Eigen::Vector3d& p, double t) const = 0;
  // Dynamic pressure p - p_hydrostatic = p + rho g z at p [Pa] (rho: the model's water
  // density, 1000 kg/m^3 by default: the basin holds fresh water); zero above the surface.
  virtual double dynamic_pressure(const Eigen::Vector3d& p, double t) const = 0;
  // All of the above at once (a model may share the work; the default calls each).
  virtual KinematicsSample sample(const Eigen::Vector3d& p, double t) const;

  // A state for sample_tracked over n_points moving points, or nullptr when the model has
  // nothing to carry (the default).
  virtual std::unique_ptr<PointTrack> track(std::size_t n_points) const;
  // out[i] = sample(points[i], t) for every i (out.size() == points.size()), where point i is
  // the same moving point on every call with `track` (from this model's track(points.size()),
  // or nullptr: then sample() itself). A model may carry work from call to call in the track;
  // what it then gives differs from sample() within a bound it documents (WaveField: round-off,
  // docs/waves.md "Tracked points"). The default calls sample().
  virtual void sample_tracked(std::span<const Eigen::Vector3d> points, double t, PointTrack* track,
                              std::span<KinematicsSample> out) const;
};

// Still water: every quantity zero (decay tests, the floater without waves).
class StillWater final : public WaveKinematics {
 public:
  double elevation(double, double, double) const override { return 0.0; }
  Eigen::Vector3d velocity(const Eigen::Vector3d&, double) const override {
    return Eigen::Vector3d::Zero();
  }
  Eigen::Vector3d acceleration(const Eigen::Vector3d&, double) const override {
    return Eigen::Vector3d::Zero();
  }
  double dynamic_pressure(const Eigen::Vector3d&, double) const override { return 0.0; }
};

}  // namespace basintwin::waves
