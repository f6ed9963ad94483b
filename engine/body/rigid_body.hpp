// A 6-DoF rigid body (docs/floater.md): quaternion attitude, mass and inertia about the
// centre of gravity, a constant added-mass matrix in the body frame, user linear and quadratic
// damping per degree of freedom, solved as (M + A) a = F; integrated by classical RK4.
//
// Data kinds (OpenFAST habit): BodyParams (fixed), BodyState (continuous state), the loads
// are the input (a callback returning a Wrench about the centre of gravity), BodyOutputs
// (motions at the motion reference point).
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "engine/body/pose.hpp"

namespace basintwin::body {

struct BodyParams {
  // Structural mass m [kg] (> 0).
  double mass = 1.0;
  // Centre of gravity G in the body frame [m].
  Eigen::Vector3d cog = Eigen::Vector3d::Zero();
  // Inertia tensor I_G about G, body axes [kg m^2]; symmetric positive definite.
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Identity();
  // Constant added-mass matrix A about G, body axes [kg, kg m, kg m^2] (the Morison model
  // assembles it from the members); symmetric positive semi-definite.
  Matrix6d added_mass = Matrix6d::Zero();
  // Motion reference point R in the body frame [m] (where motions are reported and where
  // the user damping acts).
  Eigen::Vector3d reference_point = Eigen::Vector3d::Zero();
  // User damping at R on the generalised velocity q = (v_R, omega) in the basin frame:
  // F_d = -B1 q - B2 (|q| .* q), i.e. F_d,i = -sum_j (B1_ij q_j + B2_ij |q_j| q_j).
  // B1 [N s/m, N s, N m s/rad], B2 [N s^2/m^2, N s^2/rad^2 ...]. Rows/columns 0-2 are
  // surge, sway, heave; 3-5 roll, pitch, yaw (moments about R).
  Matrix6d linear_damping = Matrix6d::Zero();
  Matrix6d quadratic_damping = Matrix6d::Zero();
};

// Empty when valid, else a message naming the field, its value and the constraint.
std::optional<std::string> validation_error(const BodyParams& params);

// Continuous state, basin frame.
struct BodyState {
  double time = 0.0;                                             // t [s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();            // of G [m]
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  // body to basin [-]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();            // of G [m/s]
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();    // omega [rad/s]

  bool finite() const;
};

// Motions at the reference point relative to a datum pose (the static equilibrium): surge,
// sway, heave [m] and roll, pitch, yaw [deg] (intrinsic z-y'-x'' angles of the rotation
// relative to the datum attitude: R = Rz(yaw) Ry(pitch) Rx(roll)).
struct BodyOutputs {
  double surge = 0.0, sway = 0.0, heave = 0.0;  // [m]
  double roll = 0.0, pitch = 0.0, yaw = 0.0;    // [deg]
};

// External loads on the body (everything except the added-mass reaction, gravity and the
// user damping, which the body adds itself), as a wrench about G in the basin frame, for a
// state at time t.
using LoadFunction = std::function<Wrench(const BodyState& state)>;

class RigidBody {
 public:
  // Throws std::invalid_argument when params are invalid.
  explicit RigidBody(BodyParams params, double gravity = 9.81);

  const BodyParams& params() const { return params_; }
  double gravity() const { return gravity_; }

  // Pose of the body frame's origin and twist of the origin for a state.
  Pose pose(const BodyState& s) const;
  Twist twist(const BodyState& s) const;
  // State with the body frame's origin at `pose`, moving with `twist` (of the origin).
  BodyState state_from(const Pose& pose, const Twist& twist = {}, double time = 0.0) const;

  // Gravity m g (-z) at G, plus the user damping at R, as a wrench about G.
  Wrench own_loads(const BodyState& s) const;

  // Accelerations (a_G, alpha), basin frame, from (M + A) a = F + own loads - omega x I omega.
  Vector6d acceleration(const BodyState& s, const Wrench& external_about_g) const;

  // One classical RK4 step of size dt [s]; `loads` is called four times (at t, t + dt/2
  // twice, t + dt). The quaternion is renormalised after the step.
  BodyState step_rk4(const BodyState& s, double dt, const LoadFunction& loads) const;

  // Motions at R relative to the datum pose.
  BodyOutputs outputs(const BodyState& s, const Pose& datum) const;

  // Generalised mass M + A about G in the basin frame for an attitude.
  Matrix6d total_mass(const Eigen::Quaterniond& attitude) const;

 private:
  struct Derivative {
    Eigen::Vector3d dx, dv, domega;
    Eigen::Vector4d dq;  // (w, x, y, z)
  };
  Derivative derivative(const BodyState& s, const LoadFunction& loads) const;

  BodyParams params_;
  double gravity_;
};

}  // namespace basintwin::body
