// A mooring system: several lines attached to one rigid body at fairlead points fixed in the
// body frame. Given the body's pose and velocity it returns the total force and moment about
// the body's reference point and each line's fairlead tension (channels tension.ML1 ...).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "engine/mooring/environment.hpp"
#include "engine/mooring/line.hpp"

namespace basintwin::mooring {

// Pose of the body: its reference point in the basin frame and its attitude.
struct BodyPose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // reference point [m], basin frame
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // body-to-basin rotation [-]
};

// Velocity of the body: of its reference point and its angular velocity, basin frame.
struct BodyVelocity {
  Eigen::Vector3d linear = Eigen::Vector3d::Zero();   // [m/s]
  Eigen::Vector3d angular = Eigen::Vector3d::Zero();  // omega [rad/s], basin frame
};

// One line of the system and where it attaches to the body.
struct AttachedLine {
  std::string name;  // channel suffix (tension.<name>); empty = "ML" + 1-based index
  LineParams line;   // anchor in the basin frame
  Eigen::Vector3d fairlead = Eigen::Vector3d::Zero();  // fairlead in the body frame [m],
                                                       // relative to the reference point
};

struct MooringLoads {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   // total line force on the body [N]
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();  // about the reference point [N m]
  std::vector<double> tensions;                      // fairlead tension per line [N]
};

struct MooringStaticSummary {
  bool converged = false;            // every line converged
  std::vector<StaticSummary> lines;  // per line, in order
  // The first failure, naming the line and mooring.lines[i].length (the index i as in the
  // floater definition's mooring.lines, which make_mooring keeps in order).
  std::string message;
};

class Mooring {
 public:
  // Throws std::invalid_argument when a line is invalid (naming it) or two lines share a
  // name.
  Mooring(std::vector<AttachedLine> lines, Environment environment = {},
          LineSolverOptions options = {});

  // Static equilibrium of every line for the body held at `pose`.
  MooringStaticSummary solve_static(const BodyPose& pose);

  // Advances every line by dt [s] with the body at (pose, velocity) at the END of the step;
  // returns the loads at t + dt.
  MooringLoads step(const BodyPose& pose, const BodyVelocity& velocity, double dt);

  // Loads of the current line states for a body at (pose, velocity), without advancing:
  // for the intermediate stages of the body's integrator.
  MooringLoads loads(const BodyPose& pose, const BodyVelocity& velocity) const;

  // Static loads (line states solved to equilibrium, on copies: the state is unchanged).
  MooringLoads static_loads(const BodyPose& pose) const;

  // Mooring stiffness matrix K [N/m, N, N m/rad] about the reference point: K = -d(F, M)/d(x,
  // theta), theta small rotations about the basin axes through the reference point, by
  // central finite differences of the static loads with steps dx [m] and dtheta [rad].
  Eigen::Matrix<double, 6, 6> stiffness_matrix(const BodyPose& pose, double dx = 1e-4,
                                               double dtheta = 1e-4) const;

  // Fairlead position and velocity of line i for a body at (pose, velocity), basin frame.
  LineInputs fairlead_inputs(std::size_t i, const BodyPose& pose,
                             const BodyVelocity& velocity = {}) const;

  // Channel names "tension.<name>", in line order.
  std::vector<std::string> tension_channels() const;
  const std::vector<std::string>& names() const { return names_; }
  std::size_t size() const { return lines_.size(); }
  const Line& line(std::size_t i) const { return lines_.at(i); }
  Line& line(std::size_t i) { return lines_.at(i); }

 private:
  MooringLoads collect(const BodyPose& pose, const std::vector<LineOutputs>& outs) const;
  // The message of a failed or refused static solve of line i, naming the line and
  // mooring.lines[i].length.
  std::string static_failure(std::size_t i, const StaticSummary& s,
                             const Eigen::Vector3d& fairlead) const;

  std::vector<Line> lines_;
  std::vector<Eigen::Vector3d> fairleads_;  // body frame
  std::vector<std::string> names_;
};

}  // namespace basintwin::mooring
