// Rigid-body checks against analytic solutions:
//  - a mass with added mass on a linear spring oscillates with T = 2 pi sqrt((m + A) / k)
//    (linear oscillator), and RK4 conserves its energy to O(dt^4);
//  - linear damping at the reference point decays with the logarithmic decrement of
//    zeta = c / (2 sqrt(k (m + A)));
//  - torque-free rotation about a principal axis of an asymmetric body keeps its angular
//    momentum (Euler's equations), and a pitch rotation reports pitch in degrees at R.
#include <cmath>

#include "engine/body/rigid_body.hpp"
#include "tests/testing/closeness.hpp"

namespace bb = basintwin::body;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;
// RK4 with 400 steps per period lengthens the period of a linear oscillator by (omega dt)^4 /
// 120 = 5e-10 relative (this test measures 5.07e-10, as does a plain RK4 model of the oscillator
// through the same zero crossings). The linear interpolation of a crossing errs at third
// order (the record is straight near its zeros). 1e-6 relative leaves a factor 2000 for both.
constexpr double kPeriodRel = 1e-6;

bb::BodyParams heave_body() {
  bb::BodyParams p;
  p.mass = 150.0;
  p.inertia = Eigen::Vector3d(40.0, 50.0, 60.0).asDiagonal();
  p.added_mass(2, 2) = 90.0;
  p.cog = Vector3d(0.0, 0.0, 0.1);
  return p;
}

// Times of the upward zero crossings of the heave of G about z0, linear interpolation.
std::vector<double> upcrossings(const std::vector<double>& t, const std::vector<double>& z) {
  std::vector<double> out;
  for (std::size_t i = 1; i < z.size(); ++i) {
    if (z[i - 1] < 0.0 && z[i] >= 0.0)
      out.push_back(t[i - 1] + (t[i] - t[i - 1]) * (-z[i - 1]) / (z[i] - z[i - 1]));
  }
  return out;
}

}  // namespace

TEST(RigidBody, DefaultParamsAreValidAndBadOnesNamed) {
  EXPECT_FALSE(bb::validation_error(bb::BodyParams{}).has_value());
  bb::BodyParams p;
  p.mass = -1.0;
  ASSERT_TRUE(bb::validation_error(p).has_value());
  EXPECT_NE(bb::validation_error(p)->find("body.mass"), std::string::npos);
  p = {};
  p.inertia(0, 0) = -1.0;
  EXPECT_NE(bb::validation_error(p)->find("body.inertia"), std::string::npos);
  EXPECT_THROW(bb::RigidBody{p}, std::invalid_argument);
}

TEST(RigidBody, MassOnSpringWithAddedMassHasTheLinearOscillatorPeriod) {
  const bb::RigidBody body(heave_body());
  const double k = 4000.0;                      // [N/m]
  const double z_eq = -150.0 * 9.81 / k + 0.1;  // G's equilibrium balances the weight
  // Spring on G: F = -k (z_G - 0.1) (rest length puts G at 0.1 without gravity).
  auto loads = [&](const bb::BodyState& s) {
    bb::Wrench w;
    w.force.z() = -k * (s.position.z() - 0.1);
    return w;
  };
  const double period = 2.0 * kPi * std::sqrt((150.0 + 90.0) / k);
  const double dt = period / 400.0;
  bb::BodyState s;
  s.position = Vector3d(0.0, 0.0, z_eq + 0.05);
  std::vector<double> t, z;
  const double e0 = 0.5 * k * 0.05 * 0.05;
  double max_energy_error = 0.0;
  for (int i = 0; i < 4000; ++i) {
    t.push_back(s.time);
    z.push_back(s.position.z() - z_eq);
    s = body.step_rk4(s, dt, loads);
    const double dz = s.position.z() - z_eq;
    const double e = 0.5 * (150.0 + 90.0) * s.velocity.squaredNorm() + 0.5 * k * dz * dz;
    max_energy_error = std::max(max_energy_error, std::abs(e - e0) / e0);
  }
  const auto up = upcrossings(t, z);
  ASSERT_GE(up.size(), 5u);
  const double measured = (up.back() - up.front()) / static_cast<double>(up.size() - 1);
  EXPECT_CLOSE(measured, period, kPeriodRel, 0.0);
  // RK4 energy drift over ten periods at 400 steps per period: ~1e-9; bound 1e-6.
  EXPECT_LT(max_energy_error, 1e-6);
  // No coupling into other DoFs: surge and rotation stay at zero.
  EXPECT_NEAR(s.position.x(), 0.0, 1e-12);
  EXPECT_NEAR(s.angular_velocity.norm(), 0.0, 1e-12);
}

TEST(RigidBody, LinearDampingAtTheReferencePointGivesTheDampingRatio) {
  bb::BodyParams p = heave_body();
  const double k = 4000.0, m_total = 240.0;
  const double zeta = 0.05;
  p.linear_damping(2, 2) = 2.0 * zeta * std::sqrt(k * m_total);
  p.reference_point = Vector3d(0.0, 0.0, 0.1);  // at G: heave damping alone, no moment arm
  const bb::RigidBody body(p);
  auto loads = [&](const bb::BodyState& s) {
    bb::Wrench w;
    w.force.z() = -k * s.position.z() + 150.0 * 9.81;  // spring with the weight pre-balanced
    return w;
  };
  const double wn = std::sqrt(k / m_total);
  const double period = 2.0 * kPi / wn;
  const double dt = period / 400.0;
  bb::BodyState s;
  s.position.z() = 0.05;
  // Peaks of z: successive maxima shrink by exp(-2 pi zeta / sqrt(1 - zeta^2)).
  std::vector<double> peaks;
  double prev2 = s.position.z(), prev1 = s.position.z();
  for (int i = 0; i < 2000; ++i) {
    s = body.step_rk4(s, dt, loads);
    const double now = s.position.z();
    if (prev1 > prev2 && prev1 >= now && prev1 > 0.0) peaks.push_back(prev1);
    prev2 = prev1;
    prev1 = now;
  }
  ASSERT_GE(peaks.size(), 3u);
  const double expected = std::exp(-2.0 * kPi * zeta / std::sqrt(1.0 - zeta * zeta));
  // Peaks are sampled at the grid (400 per period): the sampled maximum misses the true one
  // by at most (omega dt)^2 / 8 ~ 3e-5 relative.
  EXPECT_CLOSE(peaks[2] / peaks[1], expected, 1e-4, 0.0);
}

TEST(RigidBody, TorqueFreeSpinKeepsAngularMomentum) {
  bb::BodyParams p = heave_body();
  p.added_mass.setZero();
  const bb::RigidBody body(p);
  auto no_gravity = [&](const bb::BodyState&) {
    bb::Wrench w;
    w.force.z() = 150.0 * 9.81;  // cancels the weight
    return w;
  };
  bb::BodyState s;
  s.angular_velocity = Vector3d(0.3, 0.02, 0.5);  // near the stable principal axes
  auto momentum = [&](const bb::BodyState& st) {
    const Eigen::Matrix3d r = st.attitude.toRotationMatrix();
    return Vector3d(r * p.inertia * r.transpose() * st.angular_velocity);
  };
  const Vector3d h0 = momentum(s);
  for (int i = 0; i < 2000; ++i) s = body.step_rk4(s, 0.005, no_gravity);
  // Euler's equations conserve L exactly; RK4 at |omega| dt ~ 3e-3 keeps it to ~1e-10.
  EXPECT_LT((momentum(s) - h0).norm() / h0.norm(), 1e-8);
  EXPECT_NEAR(s.attitude.norm(), 1.0, 1e-12);
}

TEST(RigidBody, OutputsAtTheReferencePointInDegrees) {
  bb::BodyParams p = heave_body();
  p.reference_point = Vector3d(0.0, 0.0, 0.5);
  const bb::RigidBody body(p);
  bb::Pose datum;
  bb::Pose pose;
  pose.position = Vector3d(0.1, 0.0, 0.0);
  pose.attitude = Eigen::AngleAxisd(2.0 * kPi / 180.0, Vector3d::UnitY());
  const bb::BodyOutputs o = body.outputs(body.state_from(pose), datum);
  EXPECT_NEAR(o.pitch, 2.0, 1e-12);
  EXPECT_NEAR(o.roll, 0.0, 1e-12);
  EXPECT_NEAR(o.yaw, 0.0, 1e-12);
  // R at 0.5 m above the origin moves by 0.5 sin(2 deg) in +x under a positive pitch.
  EXPECT_NEAR(o.surge, 0.1 + 0.5 * std::sin(2.0 * kPi / 180.0), 1e-12);
  EXPECT_NEAR(o.heave, 0.5 * (std::cos(2.0 * kPi / 180.0) - 1.0), 1e-12);
}
