// Driven runs (engine/sim/driver_run.hpp, docs/drivers.md) against closed forms:
//  - forced sinusoidal heave z = a sin(w t) of a surface-piercing vertical cylinder in still
//    water: the load's first harmonic in phase with z is -(C - w^2 A33) a (hydrostatic
//    stiffness C = rho g A_wp, added mass A33 of the Morison model's bottom end,
//    rho Ca_ax (2/3) pi r^3), and in quadrature (with dz/dt) the drag's first Fourier
//    coefficient -(1/2) rho Cd_ax A (a w)^2 8 / (3 pi) (the exact coefficient of |cos| cos);
//  - a fixed, fully submerged vertical cylinder in a regular linear (Airy) wave: the inline
//    inertia and drag loads against the Morison closed forms, integrals of the linear
//    kinematics cosh k(h+z) / sinh kh over the cylinder;
//  - the motion channels give the prescribed motion back, a fixed body holds still and the
//    lines of the paper's floater follow a prescribed motion.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>

#include "engine/cases/catalog.hpp"
#include "engine/floaters/catalog.hpp"
#include "engine/sim/driver_run.hpp"
#include "engine/sim/prescribed_motion.hpp"
#include "engine/waves/dispersion.hpp"
#include "tests/testing/closeness.hpp"

namespace bs = basintwin::sim;
namespace bc = basintwin::cases;
namespace bf = basintwin::floaters;
using Eigen::Vector3d;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kRho = 1000.0, kG = 9.81;

bc::CaseSpec parse_case(const std::string& text) {
  auto parsed = bc::Catalog::builtin().parse(text);
  EXPECT_TRUE(parsed.ok()) << parsed.message();
  return *parsed.value;
}

// A vertical cylinder of diameter d from z = bottom to z = top (body frame), capped at the
// bottom only, with its mass floating it at its drawn draft.
bf::FloaterSpec cylinder(double d, double bottom, double top) {
  bf::FloaterSpec f;
  f.id = "test-cylinder";
  f.body.mass = kRho * 0.25 * kPi * d * d * std::max(0.0, -bottom);
  if (top < 0.0) f.body.mass = kRho * 0.25 * kPi * d * d * (top - bottom);
  f.body.cog = Vector3d(0.0, 0.0, bottom + 0.1);
  f.body.inertia = Vector3d(10.0, 10.0, 1.0).asDiagonal();
  basintwin::hydro::MemberParams m;
  m.name = "column";
  m.end_a = Vector3d(0.0, 0.0, bottom);
  m.end_b = Vector3d(0.0, 0.0, top);
  m.diameter = d;
  m.cap_a = true;
  m.cap_b = false;
  m.strip_length = 0.02;
  f.members.push_back(m);
  return f;
}

// First-harmonic Fourier coefficients of x against sin(w t) and cos(w t) over whole periods
// (rectangle rule on a periodic signal sampled at dt, exact to aliasing).
struct Harmonic {
  double in_sin = 0.0, in_cos = 0.0, mean = 0.0;
};
Harmonic first_harmonic(const std::vector<double>& x, double dt, double period, double t_from,
                        int periods) {
  const auto i0 = static_cast<std::size_t>(std::llround(t_from / dt));
  const auto n = static_cast<std::size_t>(std::llround(periods * period / dt));
  const double w = 2.0 * kPi / period;
  Harmonic h;
  for (std::size_t i = i0; i < i0 + n; ++i) {
    const double t = static_cast<double>(i) * dt;
    h.mean += x[i] / n;
    h.in_sin += 2.0 * x[i] * std::sin(w * t) / n;
    h.in_cos += 2.0 * x[i] * std::cos(w * t) / n;
  }
  return h;
}

const std::vector<double>& channel(const bs::RunOutput& out, const std::string& name) {
  const auto* c = out.find(name);
  if (c == nullptr) throw std::runtime_error("no channel " + name);
  return *c;
}

}  // namespace

// Forced heave: the rectangle rule over whole periods of a signal with 300 samples a period
// integrates the smooth parts to round-off; |cos| cos has a kink whose harmonics decay as
// n^-3, so its first coefficient aliases at ~1e-8. Both bounds leave room for that.
constexpr double kInPhaseRel = 1e-8;
constexpr double kDragRel = 1e-6;

TEST(DrivenRun, ForcedHeaveMatchesAddedMassStiffnessAndDrag) {
  const double d = 0.4, draft = 0.6, a = 0.05, period = 1.5;
  const double cd_ax = 2.0, ca_ax = 0.8;
  bf::FloaterSpec f = cylinder(d, -draft, 0.4);
  f.members[0].axial_drag = cd_ax;
  f.members[0].axial_added_mass = ca_ax;
  f.members[0].drag = 1.2;  // transverse drag: no transverse relative velocity in heave
  bc::CaseSpec spec = parse_case(
      R"({"name": "heave", "wave": {"type": "still"}, "gauges": ["WG9"], "duration": 15,
          "floater": "tetrasub-1to40",
          "driver": {"mode": "prescribed", "datum": "design",
                     "motion": {"type": "sinusoid", "dof": "heave", "amplitude": 0.05, "period": 1.5}}})");
  bs::DriverRunInfo info;
  const bs::RunOutput out = bs::run_driven(spec, f, {}, {}, &info);
  const double dt = out.dt;

  const double area = 0.25 * kPi * d * d;
  const double c33 = kRho * kG * area;
  const double a33 = kRho * ca_ax * 2.0 / 3.0 * kPi * std::pow(0.5 * d, 3);
  const double w = 2.0 * kPi / period;
  EXPECT_CLOSE(info.added_mass(2, 2), a33, 1e-12, 0.0);

  const Harmonic total = first_harmonic(channel(out, "force.Fz"), dt, period, 0.0, 10);
  EXPECT_CLOSE(total.mean, kRho * kG * area * draft, 1e-9, 0.0);  // buoyancy at the mean draft
  EXPECT_CLOSE(total.in_sin, -(c33 - w * w * a33) * a, kInPhaseRel, 0.0);
  const double drag_q = -0.5 * kRho * cd_ax * area * (a * w) * (a * w) * 8.0 / (3.0 * kPi);
  std::cout << "measured: in-phase " << total.in_sin << " N (closed form "
            << -(c33 - w * w * a33) * a << "), quadrature " << total.in_cos << " N (closed form "
            << drag_q << ")\n";
  EXPECT_CLOSE(total.in_cos, drag_q, kDragRel, 0.0);
  // The parts separately.
  EXPECT_CLOSE(first_harmonic(channel(out, "force.Fz.hydrostatic"), dt, period, 0.0, 10).in_sin,
               -c33 * a, kInPhaseRel, 0.0);
  EXPECT_CLOSE(first_harmonic(channel(out, "force.Fz.added_mass"), dt, period, 0.0, 10).in_sin,
               w * w * a33 * a, kInPhaseRel, 0.0);
  EXPECT_CLOSE(first_harmonic(channel(out, "force.Fz.drag"), dt, period, 0.0, 10).in_cos, drag_q,
               kDragRel, 0.0);
  for (double v : channel(out, "force.Fz.inertia")) EXPECT_EQ(v, 0.0);  // still water
  for (double v : channel(out, "force.Fx")) EXPECT_NEAR(v, 0.0, 1e-9);
  // The motion channel is the prescribed heave.
  const auto& heave = channel(out, "heave");
  for (std::size_t i = 0; i < heave.size(); i += 37) {
    EXPECT_NEAR(heave[i], a * std::sin(w * i * dt), 1e-14);
  }
  // Total = sum of the parts, sample by sample.
  const auto& fz = channel(out, "force.Fz");
  for (std::size_t i = 0; i < fz.size(); i += 11) {
    const double sum = channel(out, "force.Fz.hydrostatic")[i] +
                       channel(out, "force.Fz.inertia")[i] +
                       channel(out, "force.Fz.added_mass")[i] + channel(out, "force.Fz.drag")[i];
    EXPECT_NEAR(fz[i], sum, 1e-9 * std::abs(fz[i]) + 1e-12);
  }
}

// Fixed cylinder in a regular wave: the strips take the kinematics at their centres (the
// midpoint rule on 2 cm strips of a wave with k ~ 1 rad/m: relative error (k dz)^2 / 24 ~
// 2e-5); the field is linear (second order off), without a paddle (ideal) and without
// stretching effects below the still water level (vertical stretching leaves z < 0 alone).
constexpr double kMorisonRel = 1e-4;

TEST(DrivenRun, FixedCylinderInARegularWaveMatchesTheMorisonClosedForm) {
  const double d = 0.2, z1 = -1.2, z2 = -0.2, height = 0.1, period = 2.0, h = 3.0;
  const double cd = 1.1, ca = 0.9, cp = 1.0;
  bf::FloaterSpec f = cylinder(d, z1, z2);
  f.members[0].drag = cd;
  f.members[0].added_mass = ca;
  f.members[0].pressure = cp;
  bc::CaseSpec spec = parse_case(
      R"({"name": "fixed", "wave": {"type": "regular", "height": 0.1, "period": 2.0,
          "generation": "ideal", "second_order": false, "stretching": "vertical"},
          "gauges": ["WG9"], "duration": 10, "floater": "tetrasub-1to40",
          "driver": {"mode": "fixed", "datum": "design"}})");
  const bs::RunOutput out = bs::run_driven(spec, f);
  const double w = 2.0 * kPi / period;
  const double k = basintwin::waves::wave_number(w, h);
  const double a = 0.5 * height;
  const double x0 = spec.basin.floater_x;
  const double area = 0.25 * kPi * d * d;
  // Linear kinematics: u = a w cosh k(h+z)/sinh kh cos(k x0 - w t), du/dt = a w^2 (...) sin(k x0 -
  // w t).
  const double int_cosh = (std::sinh(k * (h + z2)) - std::sinh(k * (h + z1))) / k;
  const double int_cosh2 =
      0.5 * (z2 - z1) + (std::sinh(2 * k * (h + z2)) - std::sinh(2 * k * (h + z1))) / (4 * k);
  const double sh = std::sinh(k * h);
  const double inertia_amp = kRho * (cp + ca) * area * a * w * w * int_cosh / sh;
  const double drag_amp = 0.5 * kRho * cd * d * (a * w / sh) * (a * w / sh) * int_cosh2;
  const auto& fi = channel(out, "force.Fx.inertia");
  const auto& fd = channel(out, "force.Fx.drag");
  const auto& fx = channel(out, "force.Fx");
  double worst_i = 0.0, worst_d = 0.0, worst_total = 0.0;
  for (std::size_t i = 0; i < fx.size(); ++i) {
    const double t = i * out.dt;
    const double c = std::cos(k * x0 - w * t), s = std::sin(k * x0 - w * t);
    worst_i = std::max(worst_i, std::abs(fi[i] - inertia_amp * s));
    worst_d = std::max(worst_d, std::abs(fd[i] - drag_amp * std::abs(c) * c));
    worst_total =
        std::max(worst_total, std::abs(fx[i] - inertia_amp * s - drag_amp * std::abs(c) * c));
  }
  std::cout << "measured: inertia amplitude " << inertia_amp << " N, worst error "
            << worst_i / inertia_amp << "; drag amplitude " << drag_amp << " N, worst error "
            << worst_d / drag_amp << " (relative)\n";
  EXPECT_LT(worst_i, kMorisonRel * inertia_amp);
  EXPECT_LT(worst_d, kMorisonRel * drag_amp);
  EXPECT_LT(worst_total, kMorisonRel * (inertia_amp + drag_amp));
  for (double v : channel(out, "force.Fx.added_mass")) EXPECT_EQ(v, 0.0);  // the body is still
  for (double v : channel(out, "heave")) EXPECT_EQ(v, 0.0);
}

// A fixed capped column through the surface in a linear regular wave, end to end through the
// engine's own wave field (ideal generation, second order off): its only vertical wave load is
// the pressure on its bottom, so Fz - rho g A d equals p_d(-d) A, with the Airy pressure
// (Dean & Dalrymple 1991, section 4.3) p_d = rho g a cosh k(h + z') / cosh kh cos(k x0 - w t)
// at the stretched depth z' = h (z - eta) / (h + eta) for Wheeler stretching (Wheeler 1970),
// z' = z for vertical stretching, at several periods and drafts. Before the wave pressure was
// split consistently, the column's buoyancy up to eta added rho g A eta on top (Fz tended to
// rho g A (d + 2 eta) in long waves). The kinematics are sampled every 25 ms and interpolated
// by cubics ((w dt_k)^4 / 40 < 1e-5): 1e-3 of the amplitude, as the report of the error asked.
constexpr double kBottomPressureRel = 1e-3;

TEST(DrivenRun, FixedCappedColumnThroughTheSurfaceTakesOnlyItsBottomPressure) {
  const double d = 0.2, top = 0.5, height = 0.05, h = 3.0, a = 0.5 * height;
  for (const std::string stretching : {"wheeler", "vertical"}) {
    for (double period : {1.5, 2.5}) {
      for (double draft : {1.5, 0.6}) {
        const bf::FloaterSpec f = cylinder(d, -draft, top);
        bc::CaseSpec spec = parse_case(
            R"({"name": "fixed", "wave": {"type": "regular", "height": 0.05, "period": )" +
            std::to_string(period) + R"(, "generation": "ideal", "second_order": false,
                "stretching": ")" +
            stretching + R"("}, "gauges": ["WG9"], "duration": 10,
                "floater": "tetrasub-1to40", "driver": {"mode": "fixed", "datum": "design"}})");
        const bs::RunOutput out = bs::run_driven(spec, f);
        const double w = 2.0 * kPi / period;
        const double k = basintwin::waves::wave_number(w, h);
        const double area = 0.25 * kPi * d * d;
        const double x0 = spec.basin.floater_x;
        const double amp = kRho * kG * a * area * std::cosh(k * (h - draft)) / std::cosh(k * h);
        const auto& fz = channel(out, "force.Fz");
        double worst = 0.0;
        for (std::size_t i = 0; i < fz.size(); ++i) {
          const double t = i * out.dt;
          const double phase = std::cos(k * x0 - w * t), eta = a * phase;
          const double z = stretching == "wheeler" ? h * (-draft - eta) / (h + eta) : -draft;
          const double p_bottom = kRho * kG * a * std::cosh(k * (h + z)) / std::cosh(k * h) * phase;
          worst = std::max(worst, std::abs(fz[i] - kRho * kG * area * draft - p_bottom * area));
        }
        std::cout << stretching << ", T " << period << " s, draft " << draft
                  << " m: bottom pressure amplitude " << amp << " N, worst error of Fz "
                  << worst / amp << " (relative)\n";
        EXPECT_LT(worst, kBottomPressureRel * amp)
            << stretching << " T " << period << " draft " << draft;
        // The still-water pressure on the wetted surface does not move with the wave.
        for (double v : channel(out, "force.Fz.hydrostatic")) {
          EXPECT_NEAR(v, kRho * kG * area * draft, 1e-9 * kRho * kG * area * draft);
        }
      }
    }
  }
}

TEST(PrescribedMotion, TableSplineReproducesACubicAndItsDerivatives) {
  // A natural cubic spline reproduces any function with zero end curvature exactly only for
  // straight lines; a spline through a smooth motion converges as dt^4 (value) and dt^2
  // (acceleration). Reference: q(t) = 0.1 sin(0.5 t) sampled every 0.05 s.
  bc::MotionSpec m;
  m.type = bc::MotionType::kTable;
  for (int i = 0; i <= 400; ++i) {
    const double t = -1.0 + 0.05 * i;
    m.time.push_back(t);
    for (int j = 0; j < 6; ++j)
      m.values[j].push_back(j == 4 ? 2.0 * std::sin(0.5 * t) : 0.1 * std::sin(0.5 * t));
  }
  const bs::PrescribedMotion motion(m);
  for (double t : {2.0, 5.123, 11.7}) {
    const bs::MotionState s = motion.at(t);
    EXPECT_NEAR(s.q[0], 0.1 * std::sin(0.5 * t), 1e-9);
    EXPECT_NEAR(s.dq[0], 0.05 * std::cos(0.5 * t), 1e-8);
    EXPECT_NEAR(s.ddq[0], -0.025 * std::sin(0.5 * t), 1e-5);
    EXPECT_NEAR(s.q[4], 2.0 * kPi / 180.0 * std::sin(0.5 * t), 1e-9);  // degrees in, radians out
  }
}

TEST(PrescribedMotion, BodyKinematicsAreTheDerivativesOfThePose) {
  // Angular velocity and acceleration of the z-y-x rotation sequence checked by central
  // differences of the pose (O(h^2) = 1e-8 with h = 1e-4 s).
  bc::MotionSpec m;
  m.type = bc::MotionType::kTable;
  for (int i = 0; i <= 40; ++i) {
    const double t = 0.25 * i;
    m.time.push_back(t);
    m.values[0].push_back(0.1 * std::sin(t));
    m.values[1].push_back(0.0);
    m.values[2].push_back(0.05 * std::cos(1.3 * t));
    m.values[3].push_back(5.0 * std::sin(0.7 * t));
    m.values[4].push_back(8.0 * std::sin(1.1 * t + 0.3));
    m.values[5].push_back(3.0 * std::cos(0.9 * t));
  }
  const bs::PrescribedMotion motion(m);
  basintwin::body::Pose datum;
  datum.position = Vector3d(7.7, 15.0, -0.1);
  datum.attitude =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Vector3d(0.3, 1.0, 0.1).normalized()));
  const Vector3d ref(0.1, 0.0, 0.8);
  const double t = 4.3, hstep = 1e-4;
  const bs::BodyMotion b0 = motion.body_at(t, datum, ref),
                       bp = motion.body_at(t + hstep, datum, ref),
                       bm = motion.body_at(t - hstep, datum, ref);
  // omega from dR/dt R^T.
  const Eigen::Matrix3d rdot = (bp.pose.rotation() - bm.pose.rotation()) / (2 * hstep);
  const Eigen::Matrix3d wx = rdot * b0.pose.rotation().transpose();
  const Vector3d omega_fd(wx(2, 1), wx(0, 2), wx(1, 0));
  EXPECT_LT((omega_fd - b0.twist.angular).norm(), 1e-7);
  EXPECT_LT(((bp.twist.angular - bm.twist.angular) / (2 * hstep) - b0.angular_acceleration).norm(),
            1e-6);
  EXPECT_LT(((bp.pose.position - bm.pose.position) / (2 * hstep) - b0.twist.linear).norm(), 1e-7);
  const Vector3d pp = bp.pose.to_basin(ref), pm = bm.pose.to_basin(ref), p0 = b0.pose.to_basin(ref);
  EXPECT_LT(((pp - 2 * p0 + pm) / (hstep * hstep) - b0.reference_acceleration).norm(), 1e-4);
}

TEST(DrivenRun, PaperFloaterHeldFixedAndDrivenInSurge) {
  // The paper's floater in the R14 wave held at its equilibrium: no motion, loads finite,
  // the lines at their pretension; then forced in surge: the lines follow.
  const bf::FloaterSpec* f = bf::find_builtin_floater("tetrasub-1to40");
  ASSERT_NE(f, nullptr);
  bc::CaseSpec spec = *bc::Catalog::builtin().find_case("R14");
  spec.duration = 4.0;
  spec.output_rate_hz = 50.0;
  spec.gauges = {"WG9"};
  spec.driver.mode = bc::DriverMode::kFixed;
  bs::DriverRunInfo info;
  const bs::RunOutput fixed = bs::run_driven(spec, *f, {}, {}, &info);
  for (const char* line : {"tension.ML1", "tension.ML3"}) {
    const auto& t = channel(fixed, line);
    for (double v : t) EXPECT_NEAR(v, t.front(), 1e-6 * t.front()) << line;
  }
  for (const char* c : {"force.Fx", "force.Fz", "force.My", "mooring.Fx"}) {
    for (double v : channel(fixed, c)) EXPECT_TRUE(std::isfinite(v)) << c;
  }
  spec.driver.mode = bc::DriverMode::kPrescribed;
  spec.driver.motion.type = bc::MotionType::kSinusoid;
  spec.driver.motion.dof = 0;
  spec.driver.motion.amplitude = 0.05;
  spec.driver.motion.period = 4.0;
  spec.driver.motion.phase_deg = 90.0;  // start at +5 cm
  const auto errors = bc::validate_case(spec);
  ASSERT_TRUE(errors.empty()) << errors.front().message();
  const bs::RunOutput surge = bs::run_driven(spec, *f);
  // Surge toward the beach stretches the front lines (anchored toward the wavemaker).
  const auto& ml1 = channel(surge, "tension.ML1");
  const auto& ml3 = channel(surge, "tension.ML3");
  const std::size_t half = ml1.size() / 2;  // t = 2 s: surge -5 cm
  EXPECT_GT(ml1.front(), ml1[half]);
  EXPECT_LT(ml3.front(), ml3[half]);
  EXPECT_NEAR(channel(surge, "surge").front(), 0.05, 1e-12);
  EXPECT_NEAR(channel(surge, "surge")[half], -0.05, 1e-9);
}

TEST(WaveComponents, OneComponentIsTheRegularWaveWithItsSecondOrderAndPaddle) {
  // Reference: the catalogue's regular wave (engine/waves/focused_group.hpp): one component
  // of amplitude H/2 with phase psi at the origin. The same component given as a user
  // component, second order and flap generation on, must give the same field to the bit,
  // for the crest and the trough run.
  for (const char* psi : {"0", "180"}) {
    const std::string common =
        std::string(R"("duration": 20, "gauges": ["WG3", "WG9"], "wave": {"phase_deg": )") + psi;
    const bc::CaseSpec regular = parse_case(
        R"({"name": "reg", )" + common + R"(, "type": "regular", "height": 0.12, "period": 2.0}})");
    const bc::CaseSpec comp = parse_case(
        R"({"name": "comp", )" + common +
        R"(, "type": "components", "components": [{"frequency_hz": 0.5, "amplitude": 0.06}]}})");
    ASSERT_TRUE(comp.wave.second_order);
    const bs::RunOutput a = bs::run_wave_only(regular);
    const bs::RunOutput b = bs::run_wave_only(comp);
    ASSERT_EQ(a.names(), b.names());
    for (std::size_t i = 0; i < a.channels.size(); ++i)
      EXPECT_EQ(a.channels[i].samples, b.channels[i].samples) << a.channels[i].name;
  }
}

TEST(DrivenRun, ReplayingAFreeRunsMotionGivesItsLoads) {
  // Consistency of the two paths: the paper floater's coupled run in R14 (free), its six
  // motion channels fed back as a prescribed table, gives the same hydrodynamic load (the
  // free run's force.* has no added-mass part, so compare with force.* minus .added_mass).
  // Differences come from the spline through the 200 Hz motion samples and the free run's
  // predicted (not exact) poses at its kinematics grid: the free run samples each 25 ms node
  // at the pose extrapolated 50 ms ahead at constant velocity. Measured (physics revision 2):
  // rms 5.5e-4 to 1.2e-3 of each channel's range, and a largest difference of 2.3e-2 (Fz, one
  // sample at t = 2 s) where a strip crosses the surface at a node and the extrapolated pose
  // puts its sample point elsewhere (a 50 ms hat: one node). The table runs 1 s past the replayed
  // run, so the spline's free end (zero curvature) stays out of the comparison.
  constexpr double kReplayRmsOfRange = 5e-3;
  constexpr double kReplayMaxOfRange = 2.5e-2;
  const bf::FloaterSpec* f = bf::find_builtin_floater("tetrasub-1to40");
  ASSERT_NE(f, nullptr);
  bc::CaseSpec spec = *bc::Catalog::builtin().find_case("R14");
  spec.duration = 13.0;
  spec.gauges = {"WG9"};
  const bs::RunOutput free_run = bs::run_floater(spec, *f);
  spec.duration = 12.0;
  bc::MotionSpec& m = spec.driver.motion;
  spec.driver.mode = bc::DriverMode::kPrescribed;
  m.type = bc::MotionType::kTable;
  const char* dofs[6] = {"surge", "sway", "heave", "roll", "pitch", "yaw"};
  for (std::size_t i = 0; i < free_run.samples(); ++i) m.time.push_back(i * free_run.dt);
  for (int j = 0; j < 6; ++j) m.values[j] = channel(free_run, dofs[j]);
  const bs::RunOutput replay = bs::run_driven(spec, *f);
  for (const char* c : {"force.Fx", "force.Fz", "force.My"}) {
    const auto& want = channel(free_run, c);
    const auto& total = channel(replay, c);
    const auto& am = channel(replay, std::string(c) + ".added_mass");
    const auto [lo, hi] = std::minmax_element(want.begin(), want.end());
    const double range = *hi - *lo;
    double worst = 0.0;
    double sum2 = 0.0;
    for (std::size_t i = 0; i < total.size(); ++i) {
      const double e = total[i] - am[i] - want[i];
      worst = std::max(worst, std::abs(e));
      sum2 += e * e;
    }
    const double rms = std::sqrt(sum2 / static_cast<double>(total.size()));

    std::cout << "measured: " << c << " replay rms " << rms / range << ", max " << worst / range
              << " of the range " << range << "\n";
    EXPECT_LT(rms, kReplayRmsOfRange * range) << c;
    EXPECT_LT(worst, kReplayMaxOfRange * range) << c;
  }
  for (const char* c : {"tension.ML1", "tension.ML3"}) {
    const auto& want = channel(free_run, c);
    const auto& got = channel(replay, c);
    const auto [lo, hi] = std::minmax_element(want.begin(), want.end());
    double worst = 0.0;
    for (std::size_t i = 0; i < got.size(); ++i)
      worst = std::max(worst, std::abs(got[i] - want[i]));
    std::cout << "measured: " << c << " replay error " << worst / (*hi - *lo) << " of the range\n";
    EXPECT_LT(worst, 1e-12 * (*hi - *lo)) << c;  // the same fairlead poses, the same line steps
  }
}
