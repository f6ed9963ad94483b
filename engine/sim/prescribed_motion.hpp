// A prescribed 6-DoF motion of a floater (docs/drivers.md): the case's sinusoid or table
// (cases::MotionSpec) evaluated at any time with its first and second derivatives, and the
// body's pose, twist and accelerations that follow from it.
//
// The motion q = (surge, sway, heave [m], roll, pitch, yaw [rad]) is that of the motion
// reference point P relative to a datum pose: P(t) = P_datum + (surge, sway, heave), attitude
// R(t) = Rz(yaw) Ry(pitch) Rx(roll) R_datum (rotations about P, the order of the body's
// outputs, so the motion channels give q back). A sinusoid has exact derivatives; a table is
// interpolated per degree of freedom by a natural cubic spline (continuous acceleration,
// zero curvature at the table's ends).
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "engine/body/pose.hpp"
#include "engine/cases/case_spec.hpp"

namespace basintwin::sim {

// q, dq/dt, d2q/dt2 at one time: translations [m, m/s, m/s^2], angles [rad, rad/s, rad/s^2].
struct MotionState {
  body::Vector6d q = body::Vector6d::Zero();
  body::Vector6d dq = body::Vector6d::Zero();
  body::Vector6d ddq = body::Vector6d::Zero();
};

// The body at one time: its pose and twist (of the body frame's origin, as body::Twist), and
// the acceleration of the reference point and the angular acceleration (basin frame).
struct BodyMotion {
  body::Pose pose;
  body::Twist twist;
  Eigen::Vector3d reference_acceleration = Eigen::Vector3d::Zero();  // [m/s^2]
  Eigen::Vector3d angular_acceleration = Eigen::Vector3d::Zero();    // [rad/s^2]
};

class PrescribedMotion {
 public:
  // A motion of type kNone is the body held at the datum (a fixed body). Throws
  // std::invalid_argument for a table with fewer than two rows or non-increasing times.
  explicit PrescribedMotion(const cases::MotionSpec& spec);

  MotionState at(double t) const;

  // The body's motion at time t for the datum pose and the reference point (body frame) [m].
  BodyMotion body_at(double t, const body::Pose& datum,
                     const Eigen::Vector3d& reference_point) const;

 private:
  struct Spline {              // natural cubic spline through (time_, y)
    std::vector<double> y, m;  // values and second derivatives at the knots
  };
  cases::MotionSpec spec_;
  std::array<Spline, 6> splines_;
};

// The pose, twist and accelerations of the body for the motion state q (helper of body_at).
BodyMotion body_motion(const MotionState& s, const body::Pose& datum,
                       const Eigen::Vector3d& reference_point);

}  // namespace basintwin::sim
