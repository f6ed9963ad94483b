// Pose and velocity of a rigid body in the basin frame (docs/conventions.md: x toward the
// beach, y along the wavemaker, z up from the still water level). Shared by the body, the
// Morison model and the coupling; the body frame's origin is the floater definition's origin
// (the tower axis at the still water level for the built-ins).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace basintwin::body {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct Pose {
  // Position of the body frame's origin in the basin frame [m].
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  // Attitude: body-to-basin rotation as a unit quaternion [-].
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();

  Eigen::Matrix3d rotation() const { return attitude.toRotationMatrix(); }
  // A body-frame point p_b [m] in the basin frame [m].
  Eigen::Vector3d to_basin(const Eigen::Vector3d& p_body) const {
    return position + attitude * p_body;
  }
};

// Velocity of the body frame's origin and the angular velocity, both in the basin frame.
struct Twist {
  Eigen::Vector3d linear = Eigen::Vector3d::Zero();   // [m/s]
  Eigen::Vector3d angular = Eigen::Vector3d::Zero();  // omega [rad/s]

  // Velocity of the body point whose basin-frame arm from the origin is r [m/s].
  Eigen::Vector3d point_velocity(const Eigen::Vector3d& arm) const {
    return linear + angular.cross(arm);
  }
};

// A force and a moment about a stated point, basin frame.
struct Wrench {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   // [N]
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();  // [N m]

  Wrench& operator+=(const Wrench& o) {
    force += o.force;
    moment += o.moment;
    return *this;
  }
  // The same load about a point shifted by `shift` [m] (new point = old point + shift).
  Wrench about_shifted(const Eigen::Vector3d& shift) const {
    return {force, moment - shift.cross(force)};
  }
  Vector6d vector() const {
    Vector6d v;
    v << force, moment;
    return v;
  }
};

// Cross-product matrix: skew(a) b = a x b.
inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

// 6x6 generalised mass of a 3x3 translational mass m_t [kg] located at arm r [m] from the
// reference point: forces F = -m_t (a + alpha x r), moments r x F.
inline Matrix6d point_mass_matrix(const Eigen::Matrix3d& m_t, const Eigen::Vector3d& r) {
  const Eigen::Matrix3d rx = skew(r);
  Matrix6d m;
  m.topLeftCorner<3, 3>() = m_t;
  m.topRightCorner<3, 3>() = -m_t * rx;
  m.bottomLeftCorner<3, 3>() = rx * m_t;
  m.bottomRightCorner<3, 3>() = -rx * m_t * rx;
  return m;
}

// Transfers a 6x6 mass matrix about P to the point Q = P + d: M_Q = S^T M_P S with
// S = [I, [d]x; 0, I] (a velocity (v_Q, w) at Q is v_P = v_Q - w x d at P).
inline Matrix6d shift_mass_matrix(const Matrix6d& m_p, const Eigen::Vector3d& d) {
  Matrix6d s = Matrix6d::Identity();
  s.topRightCorner<3, 3>() = skew(d);
  return s.transpose() * m_p * s;
}

// Rotates a 6x6 matrix given in the body frame to the basin frame.
inline Matrix6d rotate_6x6(const Matrix6d& m, const Eigen::Matrix3d& r) {
  Matrix6d big = Matrix6d::Zero();
  big.topLeftCorner<3, 3>() = r;
  big.bottomRightCorner<3, 3>() = r;
  return big * m * big.transpose();
}

}  // namespace basintwin::body
