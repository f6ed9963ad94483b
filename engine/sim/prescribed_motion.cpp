#include "engine/sim/prescribed_motion.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace basintwin::sim {

using Eigen::Vector3d;

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
}  // namespace

PrescribedMotion::PrescribedMotion(const cases::MotionSpec& spec) : spec_(spec) {
  if (spec_.type != cases::MotionType::kTable) return;
  const std::vector<double>& t = spec_.time;
  const std::size_t n = t.size();
  if (n < 2) throw std::invalid_argument("driver.motion.table: at least 2 rows are needed");
  for (std::size_t i = 1; i < n; ++i) {
    if (!(t[i] > t[i - 1])) {
      throw std::invalid_argument("driver.motion.table: times must increase (row " +
                                  std::to_string(i) + ")");
    }
  }
  for (int d = 0; d < 6; ++d) {
    Spline& s = splines_[d];
    s.y = spec_.values[d];
    if (s.y.size() != n) throw std::invalid_argument("driver.motion.table: ragged columns");
    if (d >= 3) {
      for (double& v : s.y) v *= kDeg;
    }
    // Natural spline: m_0 = m_{n-1} = 0; tridiagonal system for the interior second
    // derivatives, solved by the Thomas algorithm.
    s.m.assign(n, 0.0);
    if (n < 3) continue;
    std::vector<double> diag(n, 0.0), upper(n, 0.0), rhs(n, 0.0);
    for (std::size_t i = 1; i + 1 < n; ++i) {
      const double h0 = t[i] - t[i - 1], h1 = t[i + 1] - t[i];
      diag[i] = (h0 + h1) / 3.0;
      upper[i] = h1 / 6.0;
      rhs[i] = (s.y[i + 1] - s.y[i]) / h1 - (s.y[i] - s.y[i - 1]) / h0;
    }
    for (std::size_t i = 2; i + 1 < n; ++i) {
      const double lower = (t[i] - t[i - 1]) / 6.0;
      const double w = lower / diag[i - 1];
      diag[i] -= w * upper[i - 1];
      rhs[i] -= w * rhs[i - 1];
    }
    for (std::size_t i = n - 2; i >= 1; --i) {
      s.m[i] = (rhs[i] - upper[i] * s.m[i + 1]) / diag[i];
      if (i == 1) break;
    }
  }
}

MotionState PrescribedMotion::at(double t) const {
  MotionState out;
  if (spec_.type == cases::MotionType::kSinusoid) {
    const int d = spec_.dof;
    const double scale = d >= 3 ? kDeg : 1.0;
    const double a = spec_.amplitude * scale;
    const double w = 2.0 * kPi / spec_.period;
    const double arg = w * t + spec_.phase_deg * kDeg;
    const double s = std::sin(arg), c = std::cos(arg);
    // Ramp r(t) = (1 - cos(pi t / T_r)) / 2 for t < T_r: r(0) = r'(0) = 0, r(T_r) = 1, r'(T_r) = 0.
    double r = 1.0, dr = 0.0, ddr = 0.0;
    if (spec_.ramp > 0.0 && t < spec_.ramp) {
      const double b = kPi / spec_.ramp;
      const double tc = std::max(t, 0.0);
      r = 0.5 * (1.0 - std::cos(b * tc));
      dr = 0.5 * b * std::sin(b * tc);
      ddr = 0.5 * b * b * std::cos(b * tc);
    }
    out.q[d] = a * r * s;
    out.dq[d] = a * (dr * s + r * w * c);
    out.ddq[d] = a * (ddr * s + 2.0 * dr * w * c - r * w * w * s);
  } else if (spec_.type == cases::MotionType::kTable) {
    const std::vector<double>& x = spec_.time;
    const double tc = std::clamp(t, x.front(), x.back());
    std::size_t i = static_cast<std::size_t>(std::upper_bound(x.begin(), x.end(), tc) - x.begin());
    i = std::clamp<std::size_t>(i, 1, x.size() - 1) - 1;
    const double h = x[i + 1] - x[i];
    const double a = (x[i + 1] - tc) / h, b = (tc - x[i]) / h;
    for (int d = 0; d < 6; ++d) {
      const Spline& s = splines_[d];
      const double y0 = s.y[i], y1 = s.y[i + 1], m0 = s.m[i], m1 = s.m[i + 1];
      out.q[d] = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
      out.dq[d] = (y1 - y0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0;
      out.ddq[d] = a * m0 + b * m1;
    }
  }
  return out;
}

BodyMotion body_motion(const MotionState& s, const body::Pose& datum,
                       const Vector3d& reference_point) {
  const double roll = s.q[3], pitch = s.q[4], yaw = s.q[5];
  const Eigen::Matrix3d rz = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d ry = Eigen::AngleAxisd(pitch, Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d rx = Eigen::AngleAxisd(roll, Vector3d::UnitX()).toRotationMatrix();
  BodyMotion out;
  out.pose.attitude = (Eigen::Quaterniond(rz * ry * rx) * datum.attitude).normalized();
  const Vector3d p = datum.to_basin(reference_point) + s.q.head<3>();
  out.pose.position = p - out.pose.attitude * reference_point;
  // Angular velocity of R = Rz Ry Rx (basin frame): yaw' e_z + pitch' Rz e_y + roll' Rz Ry e_x,
  // and its derivative, using d(R v)/dt = omega_R x (R v) for the rotated axes.
  const Vector3d ez = Vector3d::UnitZ();
  const Vector3d ey = rz * Vector3d::UnitY();
  const Vector3d ex = rz * ry * Vector3d::UnitX();
  const Vector3d w_z = s.dq[5] * ez;
  const Vector3d w_zy = w_z + s.dq[4] * ey;
  const Vector3d omega = w_zy + s.dq[3] * ex;
  const Vector3d alpha = s.ddq[5] * ez + s.ddq[4] * ey + s.dq[4] * w_z.cross(ey) + s.ddq[3] * ex +
                         s.dq[3] * w_zy.cross(ex);
  const Vector3d arm = out.pose.position - p;  // from P to the body frame's origin
  out.twist.angular = omega;
  out.twist.linear = s.dq.head<3>() + omega.cross(arm);
  out.reference_acceleration = s.ddq.head<3>();
  out.angular_acceleration = alpha;
  return out;
}

BodyMotion PrescribedMotion::body_at(double t, const body::Pose& datum,
                                     const Vector3d& reference_point) const {
  return body_motion(at(t), datum, reference_point);
}

}  // namespace basintwin::sim
