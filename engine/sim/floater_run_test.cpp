// The coupled floater run (engine/sim/floater_run.hpp) against analytic results and the
// reference paper:
//  - a free spar with a heave plate, no drag: the heave decay has the linear-oscillator
//    period T = 2 pi sqrt((m + A33) / (rho g A_wp)) (A33 = rho D^3 / 3 of the plate);
//  - the same spar free in linear regular waves heaves with the linear oscillator's response
//    amplitude to the bottom pressure and the plate's inertia (tending to 1 in long waves), and
//    pitches with the response of the linearised surge-pitch equations;
//  - with the plate's quadratic drag the damping ratio grows with amplitude at the slope of
//    the energy-equivalent linearisation z1 = (4 / (3 pi)) c / (m + A33), c = rho Cd A_p / 2
//    (engine/analysis/decay.hpp);
//  - tetrasub-1to40: its restoring stiffness equals the waterplane integrals minus m g z_G,
//    it stays at its static equilibrium in still water, its decay periods are those of the
//    linear 6x6 eigenproblem (stiffness of the hydrostatics and the lines, mass and added
//    mass) with surge and pitch below the wave band, and its pitch damping is 5-6 % of
//    critical (Aliyar et al. 2024, section 4.5);
//  - the paper cases (F11 and F14 crest/trough pairs, R14) run with finite, sensible motions,
//    taut lines, and back lines (ML3/ML4) working harder than the front ones (section 9);
//  - a capsizing body stops with an error naming the time and the state.
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <iostream>
#include <numeric>

#include "engine/analysis/decay.hpp"
#include "engine/cases/catalog.hpp"
#include "engine/floaters/catalog.hpp"
#include "engine/sim/floater_run.hpp"
#include "engine/sim/mooring_stiffness.hpp"
#include "engine/waves/dispersion.hpp"
#include "tests/testing/closeness.hpp"

namespace bs = basintwin::sim;
namespace bc = basintwin::cases;
namespace bf = basintwin::floaters;
namespace ba = basintwin::analysis;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRho = 1000.0, kG = 9.81;

bc::CaseSpec still_case(double duration = 60.0) {
  auto parsed = bc::Catalog::builtin().parse(
      R"({"name": "still", "wave": {"type": "still"}, "gauges": ["WG9"], "duration": )" +
      std::to_string(duration) + "}");
  EXPECT_TRUE(parsed.ok()) << parsed.message();
  return *parsed.value;
}

// A vertical cylinder D 0.4 m with a thin heave plate D 0.8 m at its bottom, ballasted low.
bf::FloaterSpec spar(double plate_cd) {
  bf::FloaterSpec f;
  f.id = "test-spar";
  f.body.mass = kRho * 0.25 * kPi * 0.16 * 0.8;  // draft 0.8 m
  f.body.cog = Vector3d(0.0, 0.0, -0.7);
  f.body.inertia = Eigen::Vector3d(30.0, 30.0, 2.0).asDiagonal();
  f.body.reference_point = Vector3d(0.0, 0.0, 0.2);
  basintwin::hydro::MemberParams hull;
  hull.name = "hull";
  hull.end_a = Vector3d(0.0, 0.0, -0.8);
  hull.end_b = Vector3d(0.0, 0.0, 0.5);
  hull.diameter = 0.4;
  hull.drag = 0.0;
  f.members.push_back(hull);
  basintwin::hydro::HeavePlateParams plate;
  plate.center = Vector3d(0.0, 0.0, -0.8);
  plate.diameter = 0.8;
  plate.thickness = 0.0;
  plate.axial_drag = plate_cd;
  f.plates.push_back(plate);
  return f;
}

double max_abs(const std::vector<double>& x, std::size_t from = 0) {
  double m = 0.0;
  for (std::size_t i = from; i < x.size(); ++i) m = std::max(m, std::abs(x[i]));
  return m;
}

double std_dev(const std::vector<double>& x) {
  const double mean = std::accumulate(x.begin(), x.end(), 0.0) / x.size();
  double s = 0.0;
  for (double v : x) s += (v - mean) * (v - mean);
  return std::sqrt(s / x.size());
}

bool all_finite(const bs::RunOutput& out) {
  for (const auto& c : out.channels) {
    for (double v : c.samples) {
      if (!std::isfinite(v)) return false;
    }
  }
  return true;
}

ba::DecayResult decay(const bs::RunOutput& out, const std::string& channel) {
  ba::DecayOptions o;
  o.equilibrium = 0.0;
  const auto* x = out.find(channel);
  EXPECT_NE(x, nullptr) << channel;
  return ba::analyse_decay(*x, out.dt, o);
}

bs::RunOutput tetrasub_decay(const std::string& dof, double amplitude,
                             bs::FloaterRunInfo* info = nullptr) {
  bc::CaseSpec spec = still_case();
  spec.floater = "tetrasub-1to40";
  if (dof == "surge") spec.initial_offset.surge = amplitude;
  if (dof == "heave") spec.initial_offset.heave = amplitude;
  if (dof == "pitch") spec.initial_offset.pitch_deg = amplitude;
  return bs::run_floater(spec, *bf::find_builtin_floater("tetrasub-1to40"), {}, {}, info);
}

// Amplitude of the first harmonic at 2 pi / period of the last four whole periods of x
// (rectangle rule over whole periods: exact for a periodic signal, to aliasing).
double last_periods_amplitude(const std::vector<double>& x, double dt, double period) {
  const double w = 2.0 * kPi / period;
  const std::size_t n = static_cast<std::size_t>(std::llround(4 * period / dt));
  const std::size_t first = x.size() - 1 - n;
  double cs = 0.0, sn = 0.0;
  for (std::size_t i = first; i < first + n; ++i) {
    cs += 2.0 * x[i] * std::cos(w * i * dt) / n;
    sn += 2.0 * x[i] * std::sin(w * i * dt) / n;
  }
  return std::hypot(cs, sn);
}

}  // namespace

TEST(FloaterRun, OptionsDefaultsAreValidAndBadOnesNamed) {
  EXPECT_NO_THROW(bs::CoupledOptions{}.validate());
  bs::CoupledOptions o;
  o.time_step = -1.0;
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("coupled.time_step = -1"), std::string::npos) << e.what();
  }
}

TEST(FloaterRun, FreeHeaveDecayWithoutDragHasTheLinearOscillatorPeriod) {
  const bf::FloaterSpec f = spar(0.0);
  bc::CaseSpec spec = still_case(40.0);
  spec.initial_offset.heave = 0.02;
  bs::FloaterRunInfo info;
  const auto out = bs::run_floater(spec, f, {}, {}, &info);
  const double a_wp = 0.25 * kPi * 0.16;
  const double a33 = kRho * 0.512 / 3.0;
  EXPECT_CLOSE(info.added_mass(2, 2), a33, 1e-12, 0.0);
  const double period = 2.0 * kPi * std::sqrt((f.body.mass + a33) / (kRho * kG * a_wp));
  const auto r = decay(out, "heave");
  ASSERT_TRUE(r.ok) << r.message;
  // RK4 at 5 ms (~600 steps per period) and parabolic peak refinement at 200 Hz: the
  // measured period is good to ~1e-4; 1e-3 leaves margin for the decay analysis.
  EXPECT_CLOSE(r.natural_period, period, 1e-3, 0.0);
  // Nothing dissipates energy: the amplitude stays (the wall-sided hull is exactly linear).
  EXPECT_LT(std::abs(r.mean_damping_ratio), 1e-3);
  // The axisymmetric body does not leave the heave axis.
  EXPECT_LT(max_abs(*out.find("surge")), 1e-9);
  EXPECT_LT(max_abs(*out.find("pitch")), 1e-7);
}

TEST(FloaterRun, PlateDragMakesTheDampingRatioGrowWithAmplitude) {
  const double cd = 4.0;
  const bf::FloaterSpec f = spar(cd);
  bc::CaseSpec spec = still_case(40.0);
  spec.initial_offset.heave = 0.08;
  const auto out = bs::run_floater(spec, f, {});
  const auto r = decay(out, "heave");
  ASSERT_TRUE(r.ok) << r.message;
  ASSERT_GE(r.half_cycles.size(), 6u);
  EXPECT_GT(r.half_cycles.front().damping_ratio, 2.0 * r.half_cycles.back().damping_ratio);
  const double a33 = kRho * 0.512 / 3.0;
  const double c = 0.5 * kRho * cd * 0.25 * kPi * 0.64;
  const double slope = 4.0 / (3.0 * kPi) * c / (f.body.mass + a33);
  // The energy-equivalent linearisation assumes the amplitude constant over a half cycle;
  // at zeta up to ~0.1 the per-half-cycle decrement departs from it by several per cent, and
  // the fit mixes in a small intercept: 15 %.
  EXPECT_CLOSE(r.zeta_slope, slope, 0.15, 0.0);
  EXPECT_LT(std::abs(r.zeta_intercept), 0.01);
}

// A free spar in linear regular waves (ideal generation, second order off): its steady heave
// against the linear oscillator (m + A33) z'' + B z' + C z = F, with the excitation of the
// bottom pressure and the plate's diffraction inertia, F = [C cosh k(h - d) / cosh kh
// - A33 w^2 sinh k(h - d) / sinh kh] a cos(k x0 - w t) (Newman 1977, section 6.17, in the
// long-wave limit of a slender body), so that |z / a| -> 1 in long waves: the body rides the
// wave. A linear heave damping B (zeta ~ 0.15) lets the start-up transient die out in the
// first 40 s, and a strong surge damping keeps the free body from drifting (without it the
// surge coupling moved the 2 s response by 2 %). Measured: 3e-4 (T = 2 s), 1.4e-3 (4 s), 4e-5
// (8 s) from linear theory; the rest is the weakly nonlinear free run at k a ~ 0.02: 1 %.
constexpr double kHeaveRaoRel = 0.01;

TEST(FloaterRun, FreeSparHeavesWithTheLinearResponseAmplitudeInRegularWaves) {
  bf::FloaterSpec f = spar(0.0);
  const double a_wp = 0.25 * kPi * 0.16, draft = 0.8, h = 3.0, a = 0.02;
  const double a33 = kRho * 0.512 / 3.0, c33 = kRho * kG * a_wp;
  const double b33 = 2.0 * 0.15 * std::sqrt(c33 * (f.body.mass + a33));
  f.body.linear_damping(2, 2) = b33;
  // The free spar has no restoring in surge: a strong linear surge damping keeps the slow
  // drift of its second-order mean load to centimetres.
  f.body.linear_damping(0, 0) = 2000.0;
  for (double period : {2.0, 4.0, 8.0}) {
    auto parsed = bc::Catalog::builtin().parse(
        R"({"name": "rao", "wave": {"type": "regular", "height": 0.04, "period": )" +
        std::to_string(period) + R"(, "generation": "ideal", "second_order": false,
            "stretching": "wheeler"}, "gauges": ["WG9"], "duration": 72})");
    ASSERT_TRUE(parsed.ok()) << parsed.message();
    const auto out = bs::run_floater(*parsed.value, f, {});
    const double w = 2.0 * kPi / period;
    const double k = basintwin::waves::wave_number(w, h);
    const double force = c33 * std::cosh(k * (h - draft)) / std::cosh(k * h) -
                         a33 * w * w * std::sinh(k * (h - draft)) / std::sinh(k * h);
    const double rao = std::abs(force) / std::hypot(c33 - w * w * (f.body.mass + a33), w * b33);
    // First harmonic of the heave over whole periods after t = 40 s.
    const double measured = last_periods_amplitude(*out.find("heave"), out.dt, period) / a;
    std::cout << "T " << period << " s: heave response " << measured << " (linear theory " << rao
              << ")\n";
    EXPECT_CLOSE(measured, rao, kHeaveRaoRel, 0.0) << "T " << period;
  }
}

// The same free spar pitching in linear regular waves, against the linearised equations of
// surge x and pitch theta about G (Newman 1977, section 6.17; Faltinsen 1990, chapter 4):
// (-w^2 M + i w B + C) [x, theta] = [F1, M5], M the rigid-body mass and inertia plus the
// Morison added mass (the run's own matrix, checked against rho Ca A L in morison_test), C55 =
// rho g (I_wp + V (z_B - z_G)), B the user damping at the reference point R moved to G, and
// the excitation of the hull's strips (Cp + Ca) rho A a_x(z) integrated in closed form over the
// wetted hull, F1 = 2 rho A a w^2 (sinh kh - sinh k(h - d)) / (k sinh kh) and M5 its moment
// about G. Linear surge and pitch damping (zeta ~ 0.15 in pitch) let the start-up transient die
// out and keep the free body from drifting. Measured: 5e-4 (T = 1.5 s), 6e-4 (4 s), 1.3e-2
// (6 s, where the body surges most and its strips move through the wave): 2 %.
constexpr double kPitchRaoRel = 0.02;

TEST(FloaterRun, FreeSparPitchesWithTheLinearResponseAmplitudeInRegularWaves) {
  bf::FloaterSpec f = spar(0.0);
  const double d = 0.8, h = 3.0, a = 0.02, area = 0.25 * kPi * 0.16, z_g = f.body.cog.z();
  const double arm = f.body.reference_point.z() - z_g;  // R above G [m]
  const double c55 = kRho * kG * (kPi * std::pow(0.4, 4) / 64.0 + area * d * (-0.5 * d - z_g));
  const double b11 = 300.0, b55 = 35.0;
  f.body.linear_damping(0, 0) = b11;
  f.body.linear_damping(4, 4) = b55;
  for (double period : {1.5, 4.0, 6.0}) {
    auto parsed = bc::Catalog::builtin().parse(
        R"({"name": "pitch-rao", "wave": {"type": "regular", "height": 0.04, "period": )" +
        std::to_string(period) + R"(, "generation": "ideal", "second_order": false,
            "stretching": "wheeler"}, "gauges": ["WG9"], "duration": 60})");
    ASSERT_TRUE(parsed.ok()) << parsed.message();
    bs::FloaterRunInfo info;
    const auto out = bs::run_floater(*parsed.value, f, {}, {}, &info);
    const double w = 2.0 * kPi / period;
    const double k = basintwin::waves::wave_number(w, h);
    // Mass about G in surge and pitch (body axes = basin axes for the upright spar).
    Eigen::Matrix2d m;
    m << f.body.mass + info.added_mass(0, 0), info.added_mass(0, 4), info.added_mass(4, 0),
        f.body.inertia(1, 1) + info.added_mass(4, 4);
    // Damping at R on (v_R, omega), v_R = v_G + arm omega: B_G = T^T diag(b11, b55) T.
    Eigen::Matrix2d t;
    t << 1.0, arm, 0.0, 1.0;
    const Eigen::Matrix2d b = t.transpose() * Eigen::Vector2d(b11, b55).asDiagonal() * t;
    Eigen::Matrix2d c = Eigen::Matrix2d::Zero();
    c(1, 1) = c55;
    // Excitation amplitudes (both in phase with sin(k x0 - w t)).
    const double sh = std::sinh(k * h);
    const double i0 = (sh - std::sinh(k * (h - d))) / k;  // int cosh k(z + h) dz, -d..0
    // int z cosh k(z + h) dz over -d..0, by parts.
    const double i1 = (0.0 - (-d) * std::sinh(k * (h - d))) / k -
                      (std::cosh(k * h) - std::cosh(k * (h - d))) / (k * k);
    const double f1 = 2.0 * kRho * area * a * w * w * i0 / sh;
    const double m5 = 2.0 * kRho * area * a * w * w * (i1 - z_g * i0) / sh;
    const Eigen::Matrix2cd z = -w * w * m.cast<std::complex<double>>() +
                               std::complex<double>(0.0, w) * b.cast<std::complex<double>>() +
                               c.cast<std::complex<double>>();
    const Eigen::Vector2cd x = z.lu().solve(Eigen::Vector2cd(f1, m5));
    const double expected_deg = std::abs(x(1)) * 180.0 / kPi;
    const double measured = last_periods_amplitude(*out.find("pitch"), out.dt, period);
    std::printf("T %.1f s: pitch amplitude %.5f deg (linear theory %.5f deg)\n", period, measured,
                expected_deg);
    EXPECT_CLOSE(measured, expected_deg, kPitchRaoRel, 0.0) << "T " << period;
  }
}

TEST(FloaterRun, TetrasubRestoringStiffnessMatchesTheWaterplaneIntegrals) {
  const bf::FloaterSpec& f = *bf::find_builtin_floater("tetrasub-1to40");
  basintwin::hydro::MorisonParams hp;
  hp.members = f.members;
  hp.plates = f.plates;
  const basintwin::hydro::MorisonModel model(hp);
  // Waterplane of the four surface-piercing columns (Newman 1977, section 6.16).
  double a_wp = 0.0, i_xx = 0.0, i_yy = 0.0;
  for (const auto& m : f.members) {
    if (m.end_a.z() < 0.0 && m.end_b.z() > 0.0) {
      const double a = 0.25 * kPi * m.diameter * m.diameter;
      const double own = kPi * std::pow(m.diameter, 4) / 64.0;
      a_wp += a;
      i_xx += a * m.end_a.y() * m.end_a.y() + own;
      i_yy += a * m.end_a.x() * m.end_a.x() + own;
    }
  }
  Vector3d c_b;
  const double volume = model.displaced_volume({}, &c_b);
  const double weight_term = f.body.mass * kG * f.body.cog.z();
  auto residual = [&](const basintwin::body::Pose& p) {
    basintwin::body::Wrench w =
        model.loads(p, {}, model.still_water(), {true, false, false}).hydrostatic;
    const Vector3d weight(0.0, 0.0, -f.body.mass * kG);
    w.force += weight;
    w.moment += (p.attitude * f.body.cog).cross(weight);
    return w;
  };
  const double h = 1e-5;
  basintwin::body::Pose up, down, pitch_p, pitch_m, roll_p, roll_m;
  up.position.z() = h;
  down.position.z() = -h;
  pitch_p.attitude = Eigen::AngleAxisd(h, Vector3d::UnitY());
  pitch_m.attitude = Eigen::AngleAxisd(-h, Vector3d::UnitY());
  roll_p.attitude = Eigen::AngleAxisd(h, Vector3d::UnitX());
  roll_m.attitude = Eigen::AngleAxisd(-h, Vector3d::UnitX());
  // Central differences of a model quadratic in the offsets: round-off only (~1e-9).
  constexpr double kRel = 1e-6;
  EXPECT_CLOSE(-(residual(up).force.z() - residual(down).force.z()) / (2 * h), kRho * kG * a_wp,
               kRel, 0.0);
  EXPECT_CLOSE(-(residual(roll_p).moment.x() - residual(roll_m).moment.x()) / (2 * h),
               kRho * kG * (i_xx + volume * c_b.z()) - weight_term, kRel, 0.0);
  EXPECT_CLOSE(-(residual(pitch_p).moment.y() - residual(pitch_m).moment.y()) / (2 * h),
               kRho * kG * (i_yy + volume * c_b.z()) - weight_term, kRel, 0.0);
}

TEST(FloaterRun, TetrasubStaysAtItsStaticEquilibrium) {
  bs::FloaterRunInfo info;
  const auto out = tetrasub_decay("none", 0.0, &info);
  ASSERT_TRUE(info.equilibrium_converged);
  ASSERT_TRUE(all_finite(out));
  // Strong pretension (paper section 2): every line well above slack.
  ASSERT_EQ(info.pretensions.size(), 4u);
  for (double t : info.pretensions) EXPECT_GT(t, 40.0);
  // The equilibrium residual is 1e-9 of the weight, and the lines start from their static
  // state: over 60 s the body may creep by a few micrometres at most.
  EXPECT_LT(max_abs(*out.find("surge")), 1e-5);
  EXPECT_LT(max_abs(*out.find("heave")), 1e-5);
  EXPECT_LT(max_abs(*out.find("pitch")), 1e-3);
  EXPECT_LT(max_abs(*out.find("roll")), 1e-6);
  // Lateral symmetry: ML1 = ML2 and ML3 = ML4.
  EXPECT_CLOSE(info.pretensions[0], info.pretensions[1], 1e-9, 0.0);
  EXPECT_CLOSE(info.pretensions[2], info.pretensions[3], 1e-9, 0.0);
}

// The natural periods of the linearised floater, from the 6x6 eigenproblem
// K v = w^2 (M + A) v about the reference point P at the static equilibrium: K the
// hydrostatic stiffness with the weight (central differences of the model's still-water
// loads, itself checked against the waterplane integrals above) plus the lines' stiffness
// (sim::mooring_stiffness, checked against the elastic catenary in mooring_stiffness_test),
// M the rigid body's mass and A the added mass the run uses, both moved to P. An independent
// path to the periods that the time-domain decay tests measure.
struct Mode {
  double period = 0.0;  // [s]
  int dof = 0;          // the degree of freedom that dominates the mode shape
};
std::vector<Mode> linear_modes(const bf::FloaterSpec& f, const bc::CaseSpec& spec) {
  basintwin::hydro::MorisonParams hp;
  hp.members = f.members;
  hp.plates = f.plates;
  const basintwin::hydro::MorisonModel model(hp);
  const bs::MooringStiffness ms = bs::mooring_stiffness(spec, f);
  const basintwin::body::Pose& datum = ms.datum;
  const Vector3d p = datum.to_basin(f.body.reference_point);
  auto load = [&](int dof, double value) {
    basintwin::body::Pose q = datum;
    if (dof < 3) {
      q.position[dof] += value;
    } else {
      const Eigen::Quaterniond r(Eigen::AngleAxisd(value, Vector3d::Unit(dof - 3)));
      q.attitude = (r * datum.attitude).normalized();
      q.position = p - q.attitude * f.body.reference_point;
    }
    const Vector3d pq = q.to_basin(f.body.reference_point);
    basintwin::body::Wrench w =
        model.loads(q, {}, model.still_water(), {true, false, false}).hydrostatic;
    const Vector3d weight(0.0, 0.0, -f.body.mass * kG);
    w.force += weight;
    // The loads' moments are about q.position; moved to the displaced P.
    w.moment += (q.attitude * f.body.cog).cross(weight) + (q.position - pq).cross(w.force);
    basintwin::body::Vector6d v;
    v << w.force, w.moment;
    return v;
  };
  basintwin::body::Matrix6d k_hydro;
  for (int j = 0; j < 6; ++j) {
    const double h = 1e-5;
    k_hydro.col(j) = -(load(j, h) - load(j, -h)) / (2.0 * h);
  }
  const basintwin::body::Matrix6d k =
      0.5 * (k_hydro + k_hydro.transpose()) + bs::symmetric_stiffness(ms);
  // Mass about G in basin axes (the equilibrium is level to 0.01 deg), moved to P.
  const Eigen::Matrix3d rot = datum.rotation();
  basintwin::body::Matrix6d m_g = basintwin::body::Matrix6d::Zero();
  m_g.topLeftCorner<3, 3>() = f.body.mass * Eigen::Matrix3d::Identity();
  m_g.bottomRightCorner<3, 3>() = rot * f.body.inertia * rot.transpose();
  bs::FloaterRunInfo info;
  bc::CaseSpec still = spec;
  still.duration = 1.0;
  bs::run_floater(still, f, {}, {}, &info);
  m_g += basintwin::body::rotate_6x6(info.added_mass, rot);
  const Vector3d g = datum.to_basin(f.body.cog);
  const basintwin::body::Matrix6d m_p = basintwin::body::shift_mass_matrix(m_g, p - g);
  Eigen::GeneralizedSelfAdjointEigenSolver<basintwin::body::Matrix6d> eig(
      0.5 * (k + k.transpose()), 0.5 * (m_p + m_p.transpose()));
  std::vector<Mode> modes;
  for (int i = 0; i < 6; ++i) {
    const double w2 = eig.eigenvalues()(i);
    if (!(w2 > 0.0)) continue;
    Mode mode;
    mode.period = 2.0 * kPi / std::sqrt(w2);
    // The dominant component, translations in m beside rotations in rad (a 1 m arm).
    eig.eigenvectors().col(i).cwiseAbs().maxCoeff(&mode.dof);
    modes.push_back(mode);
  }
  return modes;
}

TEST(FloaterRun, TetrasubDecayPeriodsMatchTheLinearEigenproblem) {
  const bf::FloaterSpec& f = *bf::find_builtin_floater("tetrasub-1to40");
  const std::vector<Mode> modes = linear_modes(f, still_case());
  struct Decay {
    const char* dof;
    int index;
    double amplitude;
  };
  // Small amplitudes: the lines' and the drag's nonlinearity stay small. The decay analysis
  // measures the damped period, longer by 1 / sqrt(1 - zeta^2) (0.2 % at zeta 6 %), on
  // records where surge and pitch exchange energy through the lines; 1.5 % covers both.
  constexpr double kPeriodRel = 0.015;
  const Decay cases[] = {{"surge", 0, 0.05}, {"heave", 2, 0.02}, {"pitch", 4, 2.0}};
  const bc::CaseSpec* f14 = bc::Catalog::builtin().find_case("F14");
  ASSERT_NE(f14, nullptr);
  for (const auto& c : cases) {
    const auto it =
        std::find_if(modes.begin(), modes.end(), [&](const Mode& m) { return m.dof == c.index; });
    ASSERT_NE(it, modes.end()) << "no " << c.dof << " mode";
    const auto r = decay(tetrasub_decay(c.dof, c.amplitude), c.dof);
    ASSERT_TRUE(r.ok) << c.dof << ": " << r.message;
    std::printf("%s: eigenproblem %.4f s, decay test %.4f s\n", c.dof, it->period,
                r.natural_period);
    EXPECT_CLOSE(r.natural_period, it->period, kPeriodRel, 0.0) << c.dof;
    EXPECT_GT(r.mean_damping_ratio, 0.01) << c.dof;
    if (std::string(c.dof) != "heave") {
      // Below the wave band of the focused groups, inside their difference-frequency range
      // (paper Figure 3).
      EXPECT_LT(1.0 / r.natural_period, f14->wave.f_min_hz) << c.dof;
      EXPECT_LT(1.0 / r.natural_period, f14->wave.f_max_hz - f14->wave.f_min_hz) << c.dof;
    }
  }
  // The paper's decay tests (section 4.5): pitch damping 5-6 % of critical at all amplitudes,
  // widened by 1 point either way for the amplitude dependence of the plate drag.
  for (double amplitude : {1.0, 2.0, 3.0}) {
    const auto r = decay(tetrasub_decay("pitch", amplitude), "pitch");
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_GE(r.mean_damping_ratio, 0.04) << amplitude << " deg";
    EXPECT_LE(r.mean_damping_ratio, 0.07) << amplitude << " deg";
  }
}

TEST(FloaterRun, PaperPairsAndRegularWaveRunWithSensibleResponses) {
  const bf::FloaterSpec& tetrasub = *bf::find_builtin_floater("tetrasub-1to40");
  std::map<std::string, bs::RunOutput> runs;
  for (const char* name : {"F11", "F11i", "F14", "F14i", "R14"}) {
    bc::CaseSpec spec = *bc::Catalog::builtin().find_case(name);
    spec.floater = "tetrasub-1to40";
    runs[name] = bs::run_floater(spec, tetrasub);
    const bs::RunOutput& out = runs[name];
    ASSERT_TRUE(all_finite(out)) << name;
    ASSERT_NE(out.find("eta.WG9"), nullptr);
    ASSERT_NE(out.find("paddle.stroke"), nullptr);
    ASSERT_NE(out.find("force.My"), nullptr);
    // Sensible for a 1:40 semi in 0.2-0.25 m crests: centimetres and degrees.
    EXPECT_GT(max_abs(*out.find("surge")), 0.02) << name;
    EXPECT_LT(max_abs(*out.find("surge")), 0.5) << name;
    EXPECT_LT(max_abs(*out.find("heave")), 0.2) << name;
    EXPECT_GT(max_abs(*out.find("pitch")), 0.5) << name;
    EXPECT_LT(max_abs(*out.find("pitch")), 10.0) << name;
    // Long-crested head seas: no sway, roll or yaw beyond round-off.
    EXPECT_LT(max_abs(*out.find("sway")), 1e-6) << name;
    EXPECT_LT(max_abs(*out.find("roll")), 1e-4) << name;
    for (const char* line : {"tension.ML1", "tension.ML2", "tension.ML3", "tension.ML4"}) {
      const auto& t = *out.find(line);
      EXPECT_GT(*std::min_element(t.begin(), t.end()), 0.0) << name << " " << line << " went slack";
    }
    // Paper section 9: the back lines see larger tension fluctuations than the front ones
    // (about twice the peak); the ratio of standard deviations must exceed 1.3.
    EXPECT_GT(std_dev(*out.find("tension.ML3")) / std_dev(*out.find("tension.ML1")), 1.3) << name;
  }
  // Crest and trough runs differ: the pair is not simply mirrored (the even part is there).
  for (const auto& [a, b] : {std::pair{"F11", "F11i"}, {"F14", "F14i"}}) {
    const auto& s0 = *runs[a].find("surge");
    const auto& s1 = *runs[b].find("surge");
    std::vector<double> even(s0.size());
    for (std::size_t i = 0; i < s0.size(); ++i) even[i] = 0.5 * (s0[i] + s1[i]);
    // The slow drift (even part) is a positive set-down toward the beach after the group.
    const std::size_t i30 = 30 * 200, i40 = 40 * 200;
    const double mean_drift =
        std::accumulate(even.begin() + i30, even.begin() + i40, 0.0) / (i40 - i30);
    EXPECT_GT(mean_drift, 0.0) << a;
    EXPECT_GT(max_abs(even), 0.05 * max_abs(s0)) << a;
  }
}

TEST(FloaterRun, KinematicsIntervalDoesNotChangeTheResult) {
  // The cubic interpolation of the kinematics in time (25 ms) against sampling at every step
  // (5 ms): motions agree to 1 % of their range (the interpolation error is ~1e-4 of smooth
  // forcing). Loads and tensions get 3 %: the strips that cross the free surface see
  // kinematics that switch to zero above it as the focused crest passes, and the cubic
  // smooths that switch.
  bc::CaseSpec spec = *bc::Catalog::builtin().find_case("F14");
  spec.duration = 40.0;
  const bf::FloaterSpec& f = *bf::find_builtin_floater("tetrasub-1to40");
  bs::CoupledOptions fine;
  fine.kinematics_interval = 0.005;
  const auto a = bs::run_floater(spec, f, {}, fine);
  const auto b = bs::run_floater(spec, f);
  for (const char* ch : {"surge", "heave", "pitch"}) {
    EXPECT_TRUE(basintwin::testing::ArraysClose(*b.find(ch), *a.find(ch), {0.0, 0.0, 0.01})) << ch;
  }
  for (const char* ch : {"tension.ML3", "force.Fx"}) {
    EXPECT_TRUE(basintwin::testing::ArraysClose(*b.find(ch), *a.find(ch), {0.0, 0.0, 0.03})) << ch;
  }
}

TEST(FloaterRun, ACapsizingBodyStopsWithTheTimeAndState) {
  bf::FloaterSpec f = spar(0.0);
  f.body.cog = Vector3d(0.0, 0.0, 1.5);  // top-heavy: negative metacentric height
  bc::CaseSpec spec = still_case(30.0);
  spec.initial_offset.pitch_deg = 1.0;
  try {
    bs::run_floater(spec, f);
    FAIL() << "the run did not stop";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("diverged at t = "), std::string::npos) << m;
    EXPECT_NE(m.find("tilt"), std::string::npos) << m;
    EXPECT_NE(m.find("pitch"), std::string::npos) << m;
  }
}

TEST(FloaterRun, RunCaseDispatchesOnTheFloater) {
  bc::CaseSpec spec = still_case(2.0);
  const auto wave_only = bs::run_case(spec);
  EXPECT_EQ(wave_only.find("surge"), nullptr);
  ASSERT_NE(wave_only.find("eta.WG9"), nullptr);
  spec.floater = "tetrasub-1to40";
  const auto coupled = bs::run_case(spec);
  ASSERT_NE(coupled.find("surge"), nullptr);
  ASSERT_NE(coupled.find("tension.ML4"), nullptr);
  EXPECT_EQ(coupled.samples(), wave_only.samples());
  spec.floater = "no-such-floater";
  EXPECT_THROW(bs::run_case(spec), std::invalid_argument);
}

namespace {

// A basin of the OC4 model's scaled depth (200 m / 50 = 4 m), long enough for its anchors
// (837.6 m / 50 = 16.75 m from the column axis).
bc::CaseSpec oc4_case(const std::string& offset_key, double offset, double duration) {
  nlohmann::json doc = nlohmann::json::parse(R"({"name": "oc4-decay", "wave": {"type": "still"},
    "basin": {"id": "oc4-basin", "width": 40, "length": 50, "depth": 4, "hinge_height": 2,
              "floater_position": {"x": 25, "y": 20}, "gauges": [{"name": "G", "x": 20, "y": 20}]},
    "floater": "oc4-deepcwind-1to50"})");
  doc["duration"] = duration;
  doc["initial_offset"][offset_key] = offset;
  auto parsed = bc::Catalog::builtin().parse(doc.dump());
  EXPECT_TRUE(parsed.ok()) << parsed.message();
  return *parsed.value;
}

}  // namespace

TEST(FloaterRun, Oc4PeriodsAreThePublishedFullScaleOnesOverSqrt50) {
  const bf::FloaterSpec& oc4 = *bf::find_builtin_floater("oc4-deepcwind-1to50");
  // Natural periods reported for the OC4 DeepCwind semi at full scale (Robertson et al. 2014,
  // NREL/TP-5000-60601, and the DeepCwind 1:50 basin tests): surge about 107 s, heave about
  // 17.5 s, pitch about 26.8 s. This model gives 114, 17.2 and 25.6 s (docs/floater.md).
  struct Expect {
    const char* dof;
    const char* key;
    double offset, full_scale_period, tolerance;
  };
  // Tolerances: the Morison model replaces WAMIT's frequency-dependent added mass by constant
  // coefficients (Ca 1 on the columns, rho D^3 / 3 on the base plates): 10 % on heave and
  // pitch; surge hangs on the catenary's horizontal stiffness in a basin whose lines we
  // discretise with 20 segments: 15 %.
  const Expect cases[] = {{"heave", "heave", 0.04, 17.5, 0.10},
                          {"pitch", "pitch_deg", 3.0, 26.8, 0.10},
                          {"surge", "surge", 0.2, 107.0, 0.15}};
  for (const auto& c : cases) {
    bs::FloaterRunInfo info;
    const auto out =
        bs::run_floater(oc4_case(c.key, c.offset, std::string(c.dof) == "surge" ? 120.0 : 40.0),
                        oc4, {}, {}, &info);
    const auto r = decay(out, c.dof);
    ASSERT_TRUE(r.ok) << c.dof << ": " << r.message;
    std::printf(
        "OC4 %s: %.3f s at model scale, %.1f s x sqrt(50) (published %.1f s); fairlead "
        "pretension %.3f N\n",
        c.dof, r.natural_period, r.natural_period * std::sqrt(50.0), c.full_scale_period,
        info.pretensions.front());
    EXPECT_CLOSE(r.natural_period, c.full_scale_period / std::sqrt(50.0), c.tolerance, 0.0)
        << c.dof;
  }
}
