// Dynamics of the lumped-mass line: parameter validation, analytic periods, energy, and the
// accuracy of the implicit scheme at a body-sized step.
//
// Sources:
//  - Mass on two springs in series with the ground on both sides: T = 2 pi sqrt(m / k), with
//    k = EA / l0 + k_s (rope and spring both act on the node) and m the node's mass plus its
//    tangential added mass rho A (l0 / 2) Cat.
//  - Simple pendulum of length l: T = 2 pi sqrt(l / g) (1 + theta0^2 / 16 + ...) (e.g.
//    Landau & Lifshitz, Mechanics, problem 11.1a); in water g becomes the buoyancy-reduced
//    (m - rho V) g / (m + rho V Can).
//  - Taut string vibration: energy of an undamped system is conserved; a dissipative
//    (L-stable) integrator may only lose it.
//  - Self-convergence: the implicit step at 5 ms against the same scheme at 0.25 ms, and a
//    snap peak at 5, 2.5 and 1.25 ms against the scheme converged at 0.15625 ms.
//  - The slack law (issue 18): T = max(0, EA strain + BA (dl/dt) / l0) is continuous where a
//    damped segment crosses l = l0, and the step carries slack-snap runs at any damping.
#include "engine/mooring/line.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/testing/closeness.hpp"

namespace basintwin::mooring {
namespace {

using Eigen::Vector3d;
constexpr double kPi = std::numbers::pi;

// Mean period from the upward zero crossings of a sampled signal (linear interpolation).
double mean_period(const std::vector<double>& t, const std::vector<double>& x) {
  std::vector<double> crossings;
  for (size_t i = 1; i < x.size(); ++i) {
    if (x[i - 1] < 0.0 && x[i] >= 0.0) {
      crossings.push_back(t[i - 1] + (t[i] - t[i - 1]) * (-x[i - 1]) / (x[i] - x[i - 1]));
    }
  }
  if (crossings.size() < 2) return NAN;
  return (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
}

TEST(LineParams, DefaultsAreValid) {
  EXPECT_FALSE(validation_error(LineParams{}).has_value());
  EXPECT_FALSE(validation_error(LineSolverOptions{}).has_value());
  EXPECT_NO_THROW(Line(LineParams{}));
}

TEST(LineParams, ErrorsNameTheFieldTheValueAndTheConstraint) {
  struct Case {
    void (*mutate)(LineParams&);
    const char* expected;
  };
  const Case cases[] = {
      {[](LineParams& p) { p.length = -1.0; }, "length = -1"},
      {[](LineParams& p) { p.diameter = 0.0; }, "diameter = 0"},
      {[](LineParams& p) { p.mass_per_length = NAN; }, "mass_per_length = nan"},
      {[](LineParams& p) { p.axial_stiffness = -5.0; }, "axial_stiffness = -5"},
      {[](LineParams& p) { p.internal_damping = -2.0; }, "internal_damping = -2"},
      {[](LineParams& p) {
         p.internal_damping = 1.0;
         p.internal_damping_ratio = 0.5;
       },
       "internal_damping_ratio = 0.5"},
      {[](LineParams& p) { p.drag_normal = -1.0; }, "drag_normal = -1"},
      {[](LineParams& p) { p.added_mass_tangential = -1.0; }, "added_mass_tangential = -1"},
      {[](LineParams& p) { p.seabed.depth = 0.0; }, "seabed.depth = 0"},
      {[](LineParams& p) { p.seabed.stiffness = -1.0; }, "seabed.stiffness = -1"},
      {[](LineParams& p) {
         p.seabed.depth = 3.0;
         p.anchor.z() = -3.5;
       },
       "anchor.z = -3.5"},
      {[](LineParams& p) { p.spring_stiffness = -10.0; }, "spring_stiffness = -10"},
      {[](LineParams& p) { p.spring_length = -0.1; }, "spring_length = -0.1"},
      {[](LineParams& p) { p.segments = 0; }, "segments = 0"},
      {[](LineParams& p) { p.segments = 1; }, "segments = 1"},
  };
  for (const auto& c : cases) {
    LineParams p;
    c.mutate(p);
    const auto err = validation_error(p);
    ASSERT_TRUE(err.has_value()) << c.expected;
    EXPECT_NE(err->find(c.expected), std::string::npos) << *err;
    EXPECT_NE(err->find("allowed"), std::string::npos) << *err;
    try {
      Line line(p);
      FAIL() << "expected std::invalid_argument for " << c.expected;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos) << e.what();
    }
  }
  Environment env;
  env.water_density = -1.0;
  EXPECT_THROW(Line(LineParams{}, env), std::invalid_argument);
  LineSolverOptions opt;
  opt.newton_tolerance = 0.0;
  EXPECT_NE(validation_error(opt)->find("newton_tolerance = 0"), std::string::npos);
}

TEST(LineParams, DampingRatioResolvesToCriticalDampingOfASegment) {
  LineParams p;
  p.internal_damping_ratio = 0.8;
  const Line line(p);
  const double l0 = p.length / p.segments;
  EXPECT_CLOSE(line.damping_ba(), 0.8 * 2.0 * l0 * std::sqrt(p.axial_stiffness * p.mass_per_length),
               1e-14, 0.0);
}

TEST(LineStep, RejectsBadStepAndInputs) {
  Line line(LineParams{});
  EXPECT_THROW(line.step({Vector3d(1, 0, 0), Vector3d::Zero()}, 0.0), std::invalid_argument);
  EXPECT_THROW(line.step({Vector3d(NAN, 0, 0), Vector3d::Zero()}, 0.01), std::invalid_argument);
}

// BDF2's period error is of order (omega dt)^2 / 12 (~4e-6 at 1000 steps per period); the
// zero-crossing interpolation adds a similar amount. 2e-4 bounds both with margin while a
// wrong mass (half-segment lumping, added mass) or stiffness term would miss by percents.
constexpr double kPeriodRel = 2e-4;

TEST(LineDynamics, MassOnRopeAndSeriesSpringMatchesItsPeriod) {
  // One segment: anchor - rope - node - spring - fixed fairlead, along x, no gravity.
  LineParams p;
  p.segments = 1;
  p.length = 0.5;
  p.axial_stiffness = 500.0;  // EA / l0 = 1000 N/m
  p.spring_stiffness = 500.0;
  p.spring_length = 0.2;
  p.mass_per_length = 0.2;  // node mass w l0 / 2 = 0.05 kg
  p.diameter = 0.01;
  p.drag_normal = 0.0;
  p.drag_tangential = 0.0;
  p.added_mass_tangential = 0.5;
  Environment env;
  env.gravity = 0.0;
  Line line(p, env);
  const Vector3d fair(0.75, 0.0, 0.0);
  ASSERT_TRUE(line.solve_static(fair).converged);
  const double x_eq = line.state().positions[1].x();
  // Equilibrium: EA/l0 (x - l0) = k_s (x_f - x - L_s).
  EXPECT_CLOSE(x_eq, (1000.0 * 0.5 + 500.0 * (0.75 - 0.2)) / 1500.0, 1e-12, 0.0);

  const double area = kPi * 0.01 * 0.01 / 4.0;
  const double mass = 0.05 + 1000.0 * area * 0.25 * 0.5;
  const double period = 2.0 * kPi * std::sqrt(mass / 1500.0);
  LineState s = line.state();
  s.positions[1].x() += 1e-3;
  line.set_state(s);
  const double dt = period / 1000.0;
  std::vector<double> t, x;
  for (int i = 0; i < 10000; ++i) {
    line.step({fair, Vector3d::Zero()}, dt);
    t.push_back(line.state().time);
    x.push_back(line.state().positions[1].x() - x_eq);
  }
  EXPECT_CLOSE(mean_period(t, x), period, kPeriodRel, 0.0);
}

struct PendulumResult {
  double measured = 0.0;
  double expected = 0.0;
};

PendulumResult run_pendulum(double rho) {
  // One near-inextensible segment from a fixed pivot; the rope-end node carries all the
  // mobile mass (w l0 / 2). The series spring is tied back to the pivot, so its force is
  // central and cannot change the period; it is kept a thousand times weaker than gravity.
  const double length = 1.0;
  const double theta0 = 5.0 * kPi / 180.0;
  LineParams p;
  p.segments = 1;
  p.length = length;
  p.mass_per_length = 1.0;  // bob mass 0.5 kg
  p.diameter = 0.02;
  p.axial_stiffness = 1e7;
  p.drag_normal = 0.0;
  p.drag_tangential = 0.0;
  p.added_mass_normal = 1.0;
  p.spring_stiffness = 1e-3 * 0.5 * 9.81 / length;
  Environment env;
  env.water_density = rho;
  Line line(p, env);
  const double m = 0.5;
  const double volume = kPi * 0.02 * 0.02 / 4.0 * length / 2.0;
  const double g_eff = (m - rho * volume) * 9.81 / (m + rho * volume);
  // Rope stretch under the bob's apparent weight (a relative 5e-7, kept for exactness).
  const double l_eff = length * (1.0 + (m - rho * volume) * 9.81 / p.axial_stiffness);
  LineState s = line.state();
  s.positions[0] = Vector3d::Zero();
  s.positions[1] = l_eff * Vector3d(std::sin(theta0), 0.0, -std::cos(theta0));
  s.velocities.assign(2, Vector3d::Zero());
  line.set_state(s);
  PendulumResult r;
  r.expected = 2.0 * kPi * std::sqrt(l_eff / g_eff) * (1.0 + theta0 * theta0 / 16.0);
  const double dt = r.expected / 1000.0;
  std::vector<double> t, x;
  for (int i = 0; i < 6000; ++i) {
    line.step({Vector3d::Zero(), Vector3d::Zero()}, dt);
    t.push_back(line.state().time);
    x.push_back(line.state().positions[1].x());
  }
  r.measured = mean_period(t, x);
  return r;
}

TEST(LineDynamics, PendulumInAirMatchesItsPeriod) {
  const PendulumResult r = run_pendulum(0.0);
  EXPECT_CLOSE(r.measured, r.expected, kPeriodRel, 0.0);
}

TEST(LineDynamics, PendulumInWaterHasBuoyancyAndNormalAddedMass) {
  const PendulumResult r = run_pendulum(1000.0);
  EXPECT_CLOSE(r.measured, r.expected, kPeriodRel, 0.0);
}

TEST(LineDynamics, EnergyIsNotCreated) {
  // A pretensioned string (no damping, no drag, Ca = 0, in air, fixed ends) plucked
  // sideways into its first mode. Vibration energy E - E_eq must not grow, and BDF2 at 100
  // steps per period may dissipate only a little of it.
  LineParams p;
  p.length = 2.0;
  p.mass_per_length = 0.05;
  p.axial_stiffness = 1e4;
  p.segments = 20;
  p.drag_normal = 0.0;
  p.drag_tangential = 0.0;
  p.added_mass_normal = 0.0;
  Environment env;
  env.water_density = 0.0;
  Line line(p, env);
  const Vector3d fair(2.02, 0.0, 0.0);  // 1 % strain: T = 100 N
  ASSERT_TRUE(line.solve_static(fair).converged);
  const double e_eq = line.mechanical_energy(fair);
  LineState s = line.state();
  for (int i = 1; i < p.segments; ++i) s.positions[i].y() += 0.01 * std::sin(kPi * i / p.segments);
  line.set_state(s);
  const double e_vib = line.mechanical_energy(fair) - e_eq;
  // First transverse mode of a string, f = sqrt(T / w) / (2 l).
  const double period = 2.0 * 2.02 / std::sqrt(100.0 / 0.05);
  const double dt = period / 100.0;
  double worst_gain = 0.0;
  for (int i = 0; i < 1000; ++i) {
    line.step({fair, Vector3d::Zero()}, dt);
    worst_gain = std::max(worst_gain, (line.mechanical_energy(fair) - e_eq - e_vib) / e_vib);
  }
  const double kept = (line.mechanical_energy(fair) - e_eq) / e_vib;
  // Round-off level: energies of order 1 J, vibration energy 1e-2 J, Newton to 1e-10 m.
  constexpr double kEnergyGainRel = 1e-6;
  EXPECT_LT(worst_gain, kEnergyGainRel);
  // BDF2 dissipates at order (omega dt)^4 per step: measured 1.5 % of the vibration energy
  // over ten periods at 100 steps per period (backward Euler, at 1 / (1 + (omega dt)^2) per
  // step, would lose 98 %).
  constexpr double kEnergyKeptAfterTenPeriods = 0.98;
  EXPECT_GT(kept, kEnergyKeptAfterTenPeriods);
}

// A 2 mm Dyneema line with its series spring (the basin's back line: EA = 3e5 N, 20
// segments) following a prescribed sinusoidal fairlead motion.
LineParams dyneema_back_line() {
  LineParams p;
  p.anchor = Vector3d(0.0, 0.0, -3.0);
  p.length = 3.5;
  p.diameter = 0.002;
  p.mass_per_length = 0.00625;
  p.axial_stiffness = 3e5;
  p.spring_stiffness = 100.0;
  p.spring_length = 0.3;
  p.segments = 20;
  p.seabed.depth = 3.0;
  return p;
}

std::vector<double> run_prescribed(double dt, LineIntegrator scheme, double duration,
                                   double sample_every, int* max_newton = nullptr) {
  LineSolverOptions opt;
  opt.integrator = scheme;
  Line line(dyneema_back_line(), {}, opt);
  const Vector3d mean(3.17, 0.0, -0.4);
  EXPECT_TRUE(line.solve_static(mean).converged);
  std::vector<double> tension;
  const int steps = static_cast<int>(std::lround(duration / dt));
  const int every = static_cast<int>(std::lround(sample_every / dt));
  const double omega = 2.0 * kPi / 2.0;
  for (int i = 1; i <= steps; ++i) {
    const double t = i * dt;
    LineInputs in;
    in.fairlead_position =
        mean + Vector3d(0.05 * std::sin(omega * t), 0.0, 0.02 * std::sin(omega * t));
    in.fairlead_velocity = omega * std::cos(omega * t) * Vector3d(0.05, 0.0, 0.02);
    const LineOutputs out = line.step(in, dt);
    if (max_newton) *max_newton = std::max(*max_newton, line.last_newton_iterations());
    if (i % every == 0) tension.push_back(out.fairlead_tension);
  }
  return tension;
}

TEST(LineDynamics, ImplicitStepAtTheBodyStepMatchesAFineStep) {
  // The rope is ~900 times stiffer than its spring: an explicit scheme needs dt < 4e-5 s.
  // At the body's 5 ms step BDF2 must reproduce a 0.25 ms solution of the same scheme.
  constexpr double kSample = 0.005;
  int newton = 0;
  const auto coarse = run_prescribed(0.005, LineIntegrator::kBdf2, 10.0, kSample, &newton);
  const auto fine = run_prescribed(0.00025, LineIntegrator::kBdf2, 10.0, kSample);
  const auto euler = run_prescribed(0.005, LineIntegrator::kBackwardEuler, 10.0, kSample);
  ASSERT_EQ(coarse.size(), fine.size());
  const auto [lo, hi] = std::minmax_element(fine.begin(), fine.end());
  double worst_bdf2 = 0.0, worst_euler = 0.0;
  for (size_t i = 0; i < fine.size(); ++i) {
    worst_bdf2 = std::max(worst_bdf2, std::abs(coarse[i] - fine[i]));
    worst_euler = std::max(worst_euler, std::abs(euler[i] - fine[i]));
  }
  // The fairlead tension swings between about 25 and 35 N. Measured: BDF2 at 5 ms is within
  // 2e-5 N of the 0.25 ms solution (2e-6 of the range), backward Euler within 5e-5 N: at
  // wave frequencies the rope is quasi-static behind its spring, and an implicit step
  // resolves that exactly. 1e-4 of the range leaves a factor 50 while a scheme that lagged
  // or damped the spring's motion would miss by percents.
  constexpr double kOfRange = 1e-4;
  EXPECT_LT(worst_bdf2, kOfRange * (*hi - *lo));
  EXPECT_LT(worst_euler, kOfRange * (*hi - *lo));
  EXPECT_GT(*hi - *lo, 5.0);  // the case is not trivial
  // Newton converges in two iterations (the second confirms); allow a few more.
  constexpr int kMaxNewton = 6;
  EXPECT_LE(newton, kMaxNewton);
}

// A 2 mm Dyneema line without a spring, hanging slack (chord 3.47 m for 3.5 m of rope) and
// jerked taut by an 8 cm fairlead motion: snap loads of kN, the case the basin's springs
// exist to avoid. The step must survive it at body-sized steps.
struct SnapRun {
  double t_min = 1e300, t_max = 0.0;
  double t_seg_min = 1e300;  // smallest segment tension seen [N]
  int max_substeps = 1;
  bool finite = true;
};

SnapRun run_snap(double dt, int max_newton, double zeta = 0.0) {
  LineParams p;
  p.anchor = Vector3d(0.0, 0.0, -3.0);
  p.length = 3.5;
  p.seabed.depth = 3.0;
  p.internal_damping_ratio = zeta;
  LineSolverOptions opt;
  opt.max_newton_iterations = max_newton;
  Line line(p, {}, opt);
  const Vector3d mean(2.3, 0.0, -0.4);
  EXPECT_TRUE(line.solve_static(mean).converged);
  SnapRun run;
  const double omega = kPi;
  for (int i = 1; i <= static_cast<int>(std::lround(6.0 / dt)); ++i) {
    const double t = i * dt;
    LineInputs in;
    in.fairlead_position = mean + std::sin(omega * t) * Vector3d(0.08, 0.0, 0.03);
    in.fairlead_velocity = omega * std::cos(omega * t) * Vector3d(0.08, 0.0, 0.03);
    const LineOutputs out = line.step(in, dt);
    run.finite = run.finite && std::isfinite(out.fairlead_tension);
    for (const double t_seg : line.segment_tensions())
      run.t_seg_min = std::min(run.t_seg_min, t_seg);
    run.t_min = std::min(run.t_min, out.fairlead_tension);
    run.t_max = std::max(run.t_max, out.fairlead_tension);
    run.max_substeps = std::max(run.max_substeps, line.last_substeps());
  }
  return run;
}

TEST(LineDynamics, SurvivesSlackAndSnapWithoutASpring) {
  for (double dt : {0.005, 0.01}) {
    const SnapRun run = run_snap(dt, LineSolverOptions{}.max_newton_iterations);
    EXPECT_TRUE(run.finite);
    EXPECT_LT(run.t_min, 1.0) << "goes slack, dt = " << dt;
    EXPECT_GT(run.t_max, 500.0) << "snaps, dt = " << dt;
  }
}

// Issue 18: with internal damping the step gave up when a segment crossed between taut and
// slack, because the damping acted only while l > l0 and the segment force jumped by
// BA (dl/dt) / l0 there. The law is now T = max(0, EA strain + BA (dl/dt) / l0), continuous
// (docs/mooring.md): the slack-snap run must complete at every damping ratio, MoorDyn's
// usual 0.8 and beyond critical, and no segment may push.
TEST(LineDynamics, DampedLineSurvivesSlackAndSnapAtAnyDampingRatio) {
  for (const double zeta : {0.1, 0.5, 0.8, 1.5}) {
    const SnapRun run = run_snap(0.005, LineSolverOptions{}.max_newton_iterations, zeta);
    EXPECT_TRUE(run.finite) << "zeta " << zeta;
    EXPECT_LT(run.t_min, 1.0) << "goes slack, zeta " << zeta;
    EXPECT_GT(run.t_max, 500.0) << "snaps, zeta " << zeta;
    EXPECT_GE(run.t_seg_min, 0.0) << "a segment pushed, zeta " << zeta;
  }
}

// The segment law is continuous where a damped segment crosses l = l0 while stretching: on
// both sides T = BA (dl/dt) / l0 + EA (l - l0) / l0 (the old law jumped from 0 to
// BA (dl/dt) / l0 there).
TEST(LineDynamics, DampedSegmentTensionIsContinuousAtTheSlackTautSwitch) {
  LineParams p;
  p.length = 1.0;
  p.segments = 2;
  p.internal_damping_ratio = 0.8;
  Line line(p);
  const double l0 = 0.5;
  const double rate = 0.1;  // dl/dt of the first segment [m/s]
  auto tension_at = [&](double len) {
    LineState s = line.state();
    s.positions = {Vector3d::Zero(), Vector3d(len, 0, 0), Vector3d(len + l0, 0, 0)};
    s.velocities = {Vector3d::Zero(), Vector3d(rate, 0, 0), Vector3d(rate, 0, 0)};
    line.set_state(s);
    return line.segment_tension(0);
  };
  const double delta = 1e-9;  // [m] either side of l0
  const double below = tension_at(l0 - delta), above = tension_at(l0 + delta);
  const double damping_part = line.damping_ba() * rate / l0;
  // The elastic part changes by EA 2 delta / l0 = 1.2e-3 N across the pair; the jump the old
  // law made was the whole damping part (here 6.9 N).
  EXPECT_NEAR(above - below, p.axial_stiffness * 2.0 * delta / l0, 1e-9);
  EXPECT_CLOSE(below, damping_part - p.axial_stiffness * delta / l0, 1e-9, 0.0);
  EXPECT_GT(damping_part, 1.0);
  // A slack segment that is shortening carries nothing.
  EXPECT_EQ(tension_at(0.9 * l0), 0.0);
}

// When even 64 sub-steps fail, the message names the time, the step, the worst node and
// segment and its state, and the fairlead.
TEST(LineDynamics, AStepThatCannotConvergeNamesWhereAndWhy) {
  try {
    run_snap(0.005, 1, 0.8);
    FAIL() << "one Newton iteration per step cannot carry a snap";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    for (const char* part :
         {"implicit step from t = ", "dt = 0.005 s", "64 sub-steps of 1 Newton iterations",
          "residual of", "at node", "segment", "strain", "strain rate", "tension", "fairlead at",
          "moving at"}) {
      EXPECT_NE(what.find(part), std::string::npos) << part << " in: " << what;
    }
  }
}

// A line jerked from slack to taut (issue 18): the front line (2 mm Dyneema, EA
// 3.1e5 N, 20 segments, internal damping ratio 0.8, 555.6 N/m series spring of 0.18 m) held
// taut at 38.5 N, let go slack (0.07 N) by a 34 cm fairlead move in 0.3 s, then jerked back
// in 0.1 s (peak fairlead speed 5 m/s). The rope is snatched taut and the spring overshoots:
// the snap peak, 41.29 N, lies 2.8 N above the final static tension. Source: the same
// scheme converged at 0.15625 ms (the 0.3125 ms run agrees to 1.5e-3 N); the spring-rope
// mode, 21 Hz, is resolved at the body's 5 ms step (omega dt = 0.68).
struct JerkRun {
  double peak = 0.0;        // largest fairlead tension after the jerk [N]
  double slack_min = 1e9;   // smallest fairlead tension while let go [N]
  double final_static = 0;  // the static tension at the final fairlead position [N]
  double seg_min = 1e300;   // smallest segment tension [N]
};

JerkRun run_jerk(double dt) {
  LineParams p;
  p.anchor = Vector3d(0.0, 0.0, -3.0);
  p.length = 4.2;
  p.axial_stiffness = 3.1e5;
  p.internal_damping_ratio = 0.8;
  p.spring_stiffness = 555.6;
  p.spring_length = 0.18;
  p.seabed.depth = 3.0;
  Line line(p);
  const Vector3d taut(3.537, 0.0, -0.3), slack(3.2, 0.0, -0.3);
  EXPECT_TRUE(line.solve_static(taut).converged);
  JerkRun run;
  run.final_static = line.outputs({taut, Vector3d::Zero()}).fairlead_tension;
  auto smooth = [](double s) {
    s = std::clamp(s, 0.0, 1.0);
    return s * s * (3.0 - 2.0 * s);
  };
  auto smooth_rate = [](double s) { return (s <= 0.0 || s >= 1.0) ? 0.0 : 6.0 * s * (1.0 - s); };
  constexpr double kLetGo = 0.3, kJerkAt = 1.0, kJerk = 0.1, kEnd = 2.0;  // [s]
  for (int k = 1; k <= static_cast<int>(std::lround(kEnd / dt)); ++k) {
    const double t = k * dt;
    double f, rate;
    if (t < kJerkAt) {
      f = 1.0 - smooth(t / kLetGo);
      rate = -smooth_rate(t / kLetGo) / kLetGo;
    } else {
      f = smooth((t - kJerkAt) / kJerk);
      rate = smooth_rate((t - kJerkAt) / kJerk) / kJerk;
    }
    const LineOutputs out = line.step({slack + f * (taut - slack), rate * (taut - slack)}, dt);
    if (t > kJerkAt) run.peak = std::max(run.peak, out.fairlead_tension);
    if (t > 0.5 && t < kJerkAt) run.slack_min = std::min(run.slack_min, out.fairlead_tension);
    for (const double s : line.segment_tensions()) run.seg_min = std::min(run.seg_min, s);
  }
  return run;
}

TEST(LineSnap, JerkedFromSlackToTautMatchesTheConvergedSnapPeakAndConverges) {
  const JerkRun reference = run_jerk(0.00015625);
  std::cout << "measured: reference snap peak " << reference.peak << " N, final static "
            << reference.final_static << " N, slack at " << reference.slack_min << " N\n";
  // It is a snap: the line was slack, and the peak overshoots the final static tension.
  EXPECT_LT(reference.slack_min, 0.2);
  EXPECT_GT(reference.peak, 1.05 * reference.final_static);
  EXPECT_GE(reference.seg_min, 0.0);
  double previous_error = 0.0;
  for (const double dt : {0.005, 0.0025, 0.00125}) {
    const JerkRun run = run_jerk(dt);
    const double error = std::abs(run.peak - reference.peak);
    std::cout << "measured: dt " << dt << " s: snap peak " << run.peak << " N, error " << error
              << " N\n";
    EXPECT_GE(run.seg_min, 0.0) << "dt " << dt;
    if (dt == 0.005) {
      // At the body's step. Measured 0.11 N (0.27 %): BDF2's phase and amplitude error on
      // the 21 Hz spring-rope mode at omega dt = 0.68, plus the crossing of the slack-taut
      // kink inside a step; 0.5 % keeps a margin.
      constexpr double kSnapPeakRel5ms = 5e-3;
      EXPECT_CLOSE(run.peak, reference.peak, kSnapPeakRel5ms, 0.0);
    } else {
      // Halving the step at least halves the error (measured: ratios 14 and 2.6, the
      // scheme's second order with the kink's first-order part).
      EXPECT_LT(error, 0.5 * previous_error) << "dt " << dt;
    }
    previous_error = error;
  }
}

TEST(LineDynamics, FailedStepsFallBackToSubSteps) {
  // With Newton cut to 5 iterations (ordinary steps take 2 to 4, the snaps up to 17 at this
  // step) the snaps cannot be taken in one step: the line must split those steps and carry
  // on.
  const SnapRun run = run_snap(0.005, 5);
  EXPECT_TRUE(run.finite);
  EXPECT_GT(run.max_substeps, 1);
  EXPECT_GT(run.t_max, 500.0);
}

// Issue 18: a line far too short or far too long for its span is refused, naming its
// length and the span (it was solved silently at 285 N, or failed after 2,033 iterations
// naming nothing). The numbers are the issue's: a 4.9 m span from the bed at 3 m.
TEST(LineStatic, RefusesALineFarTooShortOrFarTooLongForItsSpan) {
  LineParams p;
  p.anchor = Vector3d(0.0, 0.0, -3.0);
  p.seabed.depth = 3.0;
  p.spring_stiffness = 80.0;
  p.spring_length = 0.25;
  const Vector3d fair(4.01, 0.0, -0.18);  // 4.9 m from the anchor, 2.82 m above the bed
  for (const double length : {1.0, 100.0}) {
    p.length = length;
    Line line(p);
    const LineState before = line.state();
    const StaticSummary s = line.solve_static(fair);
    EXPECT_FALSE(s.converged);
    EXPECT_TRUE(s.refused);
    EXPECT_EQ(s.iterations, 0);
    const std::string expected = length == 1.0 ? "length = 1 m is far too short for its span"
                                               : "length = 100 m is far too long for its span";
    EXPECT_EQ(s.message.rfind(expected, 0), 0u) << s.message;
    EXPECT_NE(s.message.find("4.9"), std::string::npos) << s.message;
    EXPECT_EQ(line.state().positions, before.positions);  // nothing was solved
  }
  // The lengths between are solved: taut (4.5 m, as the basin's front lines) and slack with
  // part of the line on the bed (6 m < 4.01 + 2.82 m).
  for (const double length : {4.5, 6.0}) {
    p.length = length;
    EXPECT_FALSE(span_error(p, fair).has_value()) << length;
  }
  p.length = 4.5;
  Line taut(p);
  EXPECT_TRUE(taut.solve_static(fair).converged);
  // Without a bed a long line just hangs: not refused.
  p.seabed.depth = std::numeric_limits<double>::infinity();
  p.length = 100.0;
  EXPECT_FALSE(span_error(p, fair).has_value());
}

// Steady loads of a uniform flow on a taut straight line across it (both ends held): half of
// the distributed load per unit length f goes to each end, f = 0.5 rho Cdn d U^2 for a
// current U (Morison drag) and f = rho A (1 + Can) a for a flow acceleration a (Froude-Krylov
// plus added mass). The run settles under backward Euler at a 10 ms step, whose numerical
// damping removes the string's 10 Hz transient; the steady state does not depend on it.
double steady_lateral_fairlead_force(const WaterKinematics& water) {
  LineParams p;
  p.length = 3.5;
  p.mass_per_length = 1000.0 * kPi * 0.002 * 0.002 / 4.0;  // neutrally buoyant: straight
  p.drag_tangential = 0.0;
  Environment env;
  env.water = water;
  LineSolverOptions opt;
  opt.integrator = LineIntegrator::kBackwardEuler;
  Line line(p, env, opt);
  const Vector3d fair(3.5 * (1.0 + 30.0 / 3e5), 0.0, 0.0);  // T = 30 N
  EXPECT_TRUE(line.solve_static(fair).converged);
  LineOutputs out;
  for (int i = 0; i < 300; ++i) out = line.step({fair, Vector3d::Zero()}, 0.01);
  return out.fairlead_force.y();
}

// The line deflects by f L^2 / (8 T) ~ 2 mm under 30 N, turning the load off the normal by
// ~3e-3 rad: a 1e-5 relative effect. 1e-3 also covers the settling left after 3 s.
constexpr double kSteadyFlowRel = 1e-3;

TEST(LineInFlow, UniformCurrentDragSplitsBetweenTheEnds) {
  const double u = 0.2;
  WaterKinematics water;
  water.velocity = [u](const Vector3d&, double) { return Vector3d(0.0, u, 0.0); };
  const double per_length = 0.5 * 1000.0 * 1.2 * 0.002 * u * u;
  EXPECT_CLOSE(steady_lateral_fairlead_force(water), 0.5 * per_length * 3.5, kSteadyFlowRel, 0.0);
}

TEST(LineInFlow, FlowAccelerationGivesFroudeKrylovAndAddedMassLoad) {
  const double a = 0.5;
  WaterKinematics water;
  water.acceleration = [a](const Vector3d&, double) { return Vector3d(0.0, a, 0.0); };
  const double per_length = 1000.0 * kPi * 0.002 * 0.002 / 4.0 * (1.0 + 1.0) * a;
  EXPECT_CLOSE(steady_lateral_fairlead_force(water), 0.5 * per_length * 3.5, kSteadyFlowRel, 0.0);
}

}  // namespace
}  // namespace basintwin::mooring
