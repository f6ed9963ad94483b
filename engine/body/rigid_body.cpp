#include "engine/body/rigid_body.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace basintwin::body {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

bool symmetric(const Eigen::MatrixXd& m, double scale) {
  return (m - m.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * std::max(scale, 1e-300);
}

Quaterniond add_scaled(const Quaterniond& q, const Eigen::Vector4d& dq, double h) {
  return Quaterniond(q.w() + h * dq[0], q.x() + h * dq[1], q.y() + h * dq[2], q.z() + h * dq[3]);
}

}  // namespace

std::optional<std::string> validation_error(const BodyParams& p) {
  if (!(p.mass > 0.0) || !std::isfinite(p.mass)) {
    return "body.mass = " + fmt(p.mass) + " is not allowed: must be finite and > 0 kg";
  }
  if (!p.cog.allFinite()) return std::string("body.cog must be finite [m]");
  if (!p.reference_point.allFinite()) return std::string("body.reference_point must be finite [m]");
  if (!p.inertia.allFinite() || !symmetric(p.inertia, p.inertia.cwiseAbs().maxCoeff())) {
    return std::string("body.inertia must be finite and symmetric [kg m^2]");
  }
  Eigen::SelfAdjointEigenSolver<Matrix3d> ei(p.inertia);
  if (ei.eigenvalues().minCoeff() <= 0.0) {
    return "body.inertia: smallest principal moment " + fmt(ei.eigenvalues().minCoeff()) +
           " is not allowed: must be > 0 kg m^2 (positive definite)";
  }
  if (!p.added_mass.allFinite() || !symmetric(p.added_mass, p.added_mass.cwiseAbs().maxCoeff())) {
    return std::string("body.added_mass must be finite and symmetric");
  }
  Eigen::SelfAdjointEigenSolver<Matrix6d> ea(p.added_mass);
  const double scale = std::max(1.0, p.added_mass.cwiseAbs().maxCoeff());
  if (ea.eigenvalues().minCoeff() < -1e-9 * scale) {
    return "body.added_mass: smallest eigenvalue " + fmt(ea.eigenvalues().minCoeff()) +
           " is not allowed: must be >= 0 (positive semi-definite)";
  }
  if (!p.linear_damping.allFinite()) return std::string("body.linear_damping must be finite");
  if (!p.quadratic_damping.allFinite()) return std::string("body.quadratic_damping must be finite");
  for (int i = 0; i < 6; ++i) {
    if (p.linear_damping(i, i) < 0.0 || p.quadratic_damping(i, i) < 0.0) {
      return "body damping: diagonal entry " + std::to_string(i) +
             " is negative: damping must not add energy (diagonal >= 0)";
    }
  }
  return std::nullopt;
}

bool BodyState::finite() const {
  return std::isfinite(time) && position.allFinite() && attitude.coeffs().allFinite() &&
         velocity.allFinite() && angular_velocity.allFinite();
}

RigidBody::RigidBody(BodyParams params, double gravity)
    : params_(std::move(params)), gravity_(gravity) {
  if (auto e = validation_error(params_)) throw std::invalid_argument(*e);
  if (!(gravity_ > 0.0) || !std::isfinite(gravity_)) {
    throw std::invalid_argument("body gravity = " + fmt(gravity_) +
                                " is not allowed: must be > 0 m/s^2");
  }
}

Pose RigidBody::pose(const BodyState& s) const {
  Pose p;
  p.attitude = s.attitude;
  p.position = s.position - s.attitude * params_.cog;
  return p;
}

Twist RigidBody::twist(const BodyState& s) const {
  Twist t;
  t.angular = s.angular_velocity;
  const Vector3d arm_origin = -(s.attitude * params_.cog);  // from G to the origin
  t.linear = s.velocity + s.angular_velocity.cross(arm_origin);
  return t;
}

BodyState RigidBody::state_from(const Pose& pose, const Twist& twist, double time) const {
  BodyState s;
  s.time = time;
  s.attitude = pose.attitude.normalized();
  const Vector3d arm = s.attitude * params_.cog;
  s.position = pose.position + arm;
  s.velocity = twist.linear + twist.angular.cross(arm);
  s.angular_velocity = twist.angular;
  return s;
}

Matrix6d RigidBody::total_mass(const Quaterniond& attitude) const {
  const Matrix3d r = attitude.toRotationMatrix();
  Matrix6d m = Matrix6d::Zero();
  m.topLeftCorner<3, 3>() = params_.mass * Matrix3d::Identity();
  m.bottomRightCorner<3, 3>() = r * params_.inertia * r.transpose();
  return m + rotate_6x6(params_.added_mass, r);
}

Wrench RigidBody::own_loads(const BodyState& s) const {
  Wrench w;
  w.force = Vector3d(0.0, 0.0, -params_.mass * gravity_);
  const Vector3d arm_r = s.attitude * (params_.reference_point - params_.cog);  // G to R
  Vector6d q;
  q << s.velocity + s.angular_velocity.cross(arm_r), s.angular_velocity;
  const Vector6d fd =
      -params_.linear_damping * q - params_.quadratic_damping * q.cwiseAbs().cwiseProduct(q);
  const Vector3d f = fd.head<3>();
  w.force += f;
  w.moment += fd.tail<3>() + arm_r.cross(f);
  return w;
}

Vector6d RigidBody::acceleration(const BodyState& s, const Wrench& external) const {
  const Matrix3d r = s.attitude.toRotationMatrix();
  const Matrix3d inertia = r * params_.inertia * r.transpose();
  Wrench total = own_loads(s);
  total += external;
  Vector6d rhs;
  rhs << total.force, total.moment - s.angular_velocity.cross(inertia * s.angular_velocity);
  // M + A is symmetric positive definite (validated): Cholesky.
  return total_mass(s.attitude).llt().solve(rhs);
}

RigidBody::Derivative RigidBody::derivative(const BodyState& s, const LoadFunction& loads) const {
  const Vector6d a = acceleration(s, loads(s));
  Derivative d;
  d.dx = s.velocity;
  d.dv = a.head<3>();
  d.domega = a.tail<3>();
  // q' = 1/2 (0, omega) * q with omega in the basin frame.
  const Quaterniond w(0.0, s.angular_velocity.x(), s.angular_velocity.y(), s.angular_velocity.z());
  const Quaterniond prod = w * s.attitude;
  d.dq = 0.5 * Eigen::Vector4d(prod.w(), prod.x(), prod.y(), prod.z());
  return d;
}

BodyState RigidBody::step_rk4(const BodyState& s, double dt, const LoadFunction& loads) const {
  auto advance = [&](const BodyState& base, const Derivative& d, double h) {
    BodyState n;
    n.time = base.time + h;
    n.position = base.position + h * d.dx;
    n.velocity = base.velocity + h * d.dv;
    n.angular_velocity = base.angular_velocity + h * d.domega;
    n.attitude = add_scaled(base.attitude, d.dq, h).normalized();
    return n;
  };
  const Derivative k1 = derivative(s, loads);
  const Derivative k2 = derivative(advance(s, k1, 0.5 * dt), loads);
  const Derivative k3 = derivative(advance(s, k2, 0.5 * dt), loads);
  const Derivative k4 = derivative(advance(s, k3, dt), loads);
  Derivative sum;
  sum.dx = (k1.dx + 2.0 * k2.dx + 2.0 * k3.dx + k4.dx) / 6.0;
  sum.dv = (k1.dv + 2.0 * k2.dv + 2.0 * k3.dv + k4.dv) / 6.0;
  sum.domega = (k1.domega + 2.0 * k2.domega + 2.0 * k3.domega + k4.domega) / 6.0;
  sum.dq = (k1.dq + 2.0 * k2.dq + 2.0 * k3.dq + k4.dq) / 6.0;
  BodyState n = advance(s, sum, dt);
  n.time = s.time + dt;
  return n;
}

BodyOutputs RigidBody::outputs(const BodyState& s, const Pose& datum) const {
  const Pose p = pose(s);
  const Vector3d r_now = p.to_basin(params_.reference_point);
  const Vector3d r_datum = datum.to_basin(params_.reference_point);
  BodyOutputs o;
  o.surge = r_now.x() - r_datum.x();
  o.sway = r_now.y() - r_datum.y();
  o.heave = r_now.z() - r_datum.z();
  const Matrix3d rel = p.rotation() * datum.rotation().transpose();
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  o.pitch = std::asin(std::clamp(-rel(2, 0), -1.0, 1.0)) * kDeg;
  o.roll = std::atan2(rel(2, 1), rel(2, 2)) * kDeg;
  o.yaw = std::atan2(rel(1, 0), rel(0, 0)) * kDeg;
  return o;
}

}  // namespace basintwin::body
