// The mooring system: series stiffness of a taut line with its spring, the 6x6 stiffness
// matrix about the body's reference point, symmetry of a laterally symmetric layout, and
// static equilibrium as a rest state of the dynamics.
//
// Sources:
//  - Springs in series: k = 1 / (1 / k_s + L / EA) for a straight weightless rope of
//    unstretched length L in series with a spring k_s.
//  - A string under tension T between points a distance D apart has lateral stiffness T / D
//    at its end (e.g. Irvine 1981, ch. 1); with the axial stiffness k along the chord n the
//    end stiffness is K_t = k n n^T + (T / D)(I - n n^T).
//  - Rigid-body kinematics of a fairlead at arm a from the reference point: for a small
//    translation u and rotation theta the fairlead moves by u + theta x a, and the moment
//    a x F changes by (theta x a) x F + a x dF. With A = [a]x and F the static force this
//    gives K = [[K_t, -K_t A], [A K_t, -[F]x A - A K_t A]].
#include "engine/mooring/mooring.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "tests/testing/closeness.hpp"

namespace basintwin::mooring {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Matrix3d skew(const Vector3d& a) {
  Matrix3d m;
  m << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return m;
}

// A Dyneema-like rope with a spring; neutrally buoyant (w = rho A) so that it is straight.
LineParams taut_line(const Vector3d& anchor, bool neutral) {
  LineParams p;
  p.anchor = anchor;
  p.length = 3.5;
  p.diameter = 0.002;
  p.mass_per_length = neutral ? 1000.0 * std::numbers::pi * 0.002 * 0.002 / 4.0 : 0.00625;
  p.axial_stiffness = 3e5;
  p.spring_stiffness = 100.0;
  p.spring_length = 0.3;
  p.segments = 20;
  return p;
}

constexpr double kSeries = 1.0 / (1.0 / 100.0 + 3.5 / 3e5);  // [N/m]

// For a weightless straight line the tension is linear in the chord length, so a central
// difference is exact; what remains is the static solve's residual (1e-10 of the force
// scale, ~3e-9 N) over a tension step of 0.2 N.
constexpr double kStraightRel = 1e-6;

double tension_at(Line& line, const Vector3d& fair) {
  const StaticSummary s = line.solve_static(fair);
  EXPECT_TRUE(s.converged) << s.message;
  return line.outputs({fair, Vector3d::Zero()}).fairlead_tension;
}

TEST(SeriesStiffness, TautLineWithSpringMatchesSpringsInSeries) {
  Line line(taut_line(Vector3d::Zero(), true));
  const Vector3d dir = Vector3d(3.0, 0.0, 2.6).normalized();
  const double chord = 3.5 * (1.0 + 30.0 / 3e5) + 0.3 + 30.0 / 100.0;  // 30 N of pretension
  const double delta = 1e-3;
  const double t_plus = tension_at(line, dir * (chord + delta));
  const double t_minus = tension_at(line, dir * (chord - delta));
  EXPECT_CLOSE(0.5 * (t_plus + t_minus), 30.0, kStraightRel, 0.0);
  EXPECT_CLOSE((t_plus - t_minus) / (2.0 * delta), kSeries, kStraightRel, 0.0);
}

TEST(SeriesStiffness, SaggingDyneemaLineStaysCloseToSpringsInSeries) {
  // The real 2 mm Dyneema sinks (0.031 N/m in water): 0.1 N of weight under 30 N. Irvine's
  // sag correction to the axial stiffness is of order (w L cos(angle) / T)^2 / 12 ~ 1e-6, and
  // the weight tilts the end of the line by ~0.1 deg; 1e-3 covers both.
  constexpr double kSagRel = 1e-3;
  Line line(taut_line(Vector3d::Zero(), false));
  const Vector3d dir = Vector3d(3.0, 0.0, 2.6).normalized();
  const double chord = 3.5 * (1.0 + 30.0 / 3e5) + 0.3 + 30.0 / 100.0;
  const double delta = 1e-3;
  const double k =
      (tension_at(line, dir * (chord + delta)) - tension_at(line, dir * (chord - delta))) /
      (2.0 * delta);
  EXPECT_CLOSE(k, kSeries, kSagRel, 0.0);
}

TEST(StiffnessMatrix, SingleStraightLineMatchesTheRigidBodyFormula) {
  // Neutrally buoyant line along x, fairlead at arm a below and behind the reference point.
  const Vector3d arm(0.3, 0.2, -0.5);
  const double chord = 3.5 * (1.0 + 30.0 / 3e5) + 0.3 + 30.0 / 100.0;
  const Vector3d anchor = arm - Vector3d(chord, 0.0, 0.0);
  Mooring mooring({{"ML1", taut_line(anchor, true), arm}});
  const BodyPose pose;
  ASSERT_TRUE(mooring.solve_static(pose).converged);
  const MooringLoads loads = mooring.loads(pose, {});
  const Vector3d force = loads.force;
  EXPECT_CLOSE(force.x(), -30.0, 1e-6, 0.0);

  const double tension = -force.x();
  const Vector3d n = Vector3d::UnitX();
  const Matrix3d kt =
      kSeries * n * n.transpose() + tension / chord * (Matrix3d::Identity() - n * n.transpose());
  const Matrix3d a = skew(arm);
  Eigen::Matrix<double, 6, 6> expected;
  expected << kt, -kt * a, a * kt, -skew(force) * a - a * kt * a;
  const Eigen::Matrix<double, 6, 6> k = mooring.stiffness_matrix(pose);
  // Central differences with 1e-4 steps: truncation error ~ (1e-4 / chord)^2 relative of the
  // geometric terms, plus the static residual (~3e-9 N) over force changes of ~1e-3 N.
  constexpr double kFdAbsOfMax = 1e-5;
  const double scale = expected.cwiseAbs().maxCoeff();
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      EXPECT_CLOSE(k(i, j), expected(i, j), 0.0, kFdAbsOfMax * scale)
          << "K(" << i << "," << j << ")";
    }
  }
}

// The tetrasub-like layout: ML1/ML2 share the front fairlead, ML3/ML4 at the rear tanks,
// symmetric about the xz plane (the layout of bench/mooring_bench.cpp).
Mooring basin_like() {
  auto line = [](double length, const Vector3d& fair, double heading_deg) {
    const double d = length * (1.0 + 30.0 / 3e5) + 0.3 + 0.3;
    const double r = std::sqrt(d * d - 2.6 * 2.6);
    const double h = heading_deg * std::numbers::pi / 180.0;
    LineParams p =
        taut_line(Vector3d(fair.x() + r * std::cos(h), fair.y() + r * std::sin(h), -3.0), false);
    p.length = length;
    p.seabed.depth = 3.0;
    return p;
  };
  const Vector3d front(-1.2, 0.0, -0.4), left(0.6, 1.04, -0.4), right(0.6, -1.04, -0.4);
  return Mooring({{"", line(4.5, front, 150.0), front},
                  {"", line(4.5, front, 210.0), front},
                  {"", line(3.5, left, 60.0), left},
                  {"", line(3.5, right, -60.0), right}});
}

TEST(MooringSystem, SymmetricLayoutHasNoSwayRollOrYawLoad) {
  Mooring mooring = basin_like();
  EXPECT_EQ(mooring.tension_channels(),
            (std::vector<std::string>{"tension.ML1", "tension.ML2", "tension.ML3", "tension.ML4"}));
  const BodyPose pose;
  const MooringStaticSummary s = mooring.solve_static(pose);
  ASSERT_TRUE(s.converged) << s.message;
  const MooringLoads l = mooring.loads(pose, {});
  // Mirror-image lines solve to the same tension up to the static tolerance (1e-10).
  constexpr double kMirrorRel = 1e-8;
  EXPECT_CLOSE(l.tensions[0], l.tensions[1], kMirrorRel, 0.0);
  EXPECT_CLOSE(l.tensions[2], l.tensions[3], kMirrorRel, 0.0);
  const double scale = l.force.norm();
  EXPECT_GT(l.tensions[0], 25.0);  // strongly pretensioned, as in the basin
  EXPECT_NEAR(l.force.y(), 0.0, kMirrorRel * scale);
  EXPECT_NEAR(l.moment.x(), 0.0, kMirrorRel * scale);
  EXPECT_NEAR(l.moment.z(), 0.0, kMirrorRel * scale);
  // Stiffness: surge-sway and sway-pitch decouple by symmetry.
  const auto k = mooring.stiffness_matrix(pose);
  const double kmax = k.cwiseAbs().maxCoeff();
  constexpr double kDecoupledOfMax = 1e-5;  // finite-difference noise, as above
  EXPECT_NEAR(k(0, 1), 0.0, kDecoupledOfMax * kmax);
  EXPECT_NEAR(k(1, 4), 0.0, kDecoupledOfMax * kmax);
  EXPECT_GT(k(0, 0), 0.0);
  EXPECT_GT(k(1, 1), 0.0);
  // The translational block is the Hessian of the lines' potential energy: symmetric.
  EXPECT_NEAR(k(0, 2), k(2, 0), kDecoupledOfMax * kmax);
}

TEST(MooringSystem, StaticEquilibriumIsARestStateOfTheDynamics) {
  Mooring mooring = basin_like();
  const BodyPose pose;
  ASSERT_TRUE(mooring.solve_static(pose).converged);
  const MooringLoads at_rest = mooring.loads(pose, {});
  MooringLoads now;
  for (int i = 0; i < 400; ++i) now = mooring.step(pose, {}, 0.005);
  // A static residual of 1e-10 of the force scale can only set off motion of that order.
  constexpr double kRestAbs = 1e-6;  // [N]
  for (std::size_t i = 0; i < now.tensions.size(); ++i) {
    EXPECT_NEAR(now.tensions[i], at_rest.tensions[i], kRestAbs) << mooring.names()[i];
  }
}

TEST(MooringSystem, MovingTheBodyMovesTheFairleadsRigidly) {
  Mooring mooring = basin_like();
  BodyPose pose;
  pose.position = Vector3d(0.1, -0.05, 0.02);
  pose.rotation = Eigen::AngleAxisd(0.05, Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  BodyVelocity vel;
  vel.linear = Vector3d(0.1, 0.0, -0.05);
  vel.angular = Vector3d(0.0, 0.2, 0.0);
  const LineInputs in = mooring.fairlead_inputs(0, pose, vel);
  const Vector3d arm = pose.rotation * Vector3d(-1.2, 0.0, -0.4);
  EXPECT_TRUE(in.fairlead_position.isApprox(pose.position + arm, 1e-15));
  EXPECT_TRUE(in.fairlead_velocity.isApprox(vel.linear + vel.angular.cross(arm), 1e-15));
  // Surging the body downwave (+x, away from the front anchors upwave of it) loads the front
  // lines and slackens the back ones: the front/back opposition of the paper's records.
  ASSERT_TRUE(mooring.solve_static(BodyPose{}).converged);
  const MooringLoads before = mooring.loads(BodyPose{}, {});
  BodyPose surged;
  surged.position.x() = 0.02;
  const MooringLoads after = mooring.static_loads(surged);
  EXPECT_GT(after.tensions[0], before.tensions[0]);
  EXPECT_LT(after.tensions[2], before.tensions[2]);
}

TEST(MooringSystem, ErrorsNameTheLine) {
  LineParams bad;
  bad.length = -1.0;
  try {
    Mooring m({{"ML1", LineParams{}, Vector3d::Zero()}, {"ML2", bad, Vector3d::Zero()}});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ML2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("length = -1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(
      Mooring({{"A", LineParams{}, Vector3d::Zero()}, {"A", LineParams{}, Vector3d::Zero()}}),
      std::invalid_argument);
}

// Issue 18: a static solve that cannot be done names the line and the floater field
// mooring.lines[i].length with the span; the index is the line's place in the list.
TEST(MooringSystem, StaticRefusalNamesTheLineAndItsLengthField) {
  LineParams good = taut_line(Vector3d(-4.0, 0.0, -3.0), false);
  LineParams too_long = good;
  too_long.length = 100.0;
  too_long.seabed.depth = 3.0;
  Mooring m({{"front", good, Vector3d::Zero()}, {"back", too_long, Vector3d::Zero()}});
  const MooringStaticSummary s = m.solve_static(BodyPose{});
  EXPECT_FALSE(s.converged);
  EXPECT_TRUE(s.lines[0].converged);
  EXPECT_TRUE(s.lines[1].refused);
  EXPECT_EQ(s.message.rfind("line back: mooring.lines[1].length = 100 m is far too long", 0), 0u)
      << s.message;
  try {
    m.static_loads(BodyPose{});
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("mooring.lines[1].length = 100 m"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace basintwin::mooring
