// Morison model checks against closed-form values:
//  - hydrostatics of a three-column semi with a centre column, braces and heave plates:
//    displaced volume, and heave, roll and pitch restoring stiffness against the waterplane
//    integrals K33 = rho g A_wp, K44 = rho g (I_xx,wp) + rho g V z_B,
//    K55 = rho g (I_yy,wp) + rho g V z_B, K35 = -rho g sum A x (Newman 1977, Marine
//    Hydrodynamics, section 6.16; the body's weight term is the body's, not tested here);
//  - the buoyancy is nonlinear: a deep heave offset displaces exactly A dz more volume;
//  - added mass of a submerged cylinder (rho Ca pi D^2 / 4 L) and of a heave plate
//    (Ca_ax rho D^3 / 3) and their moment arms; fluid inertia in a uniformly accelerating
//    fluid is rho V (Cp + Ca) a (Morison et al. 1950);
//  - drag in a uniform current is 1/2 rho Cd D L u^2, and equal for the body moving through
//    still water at -u (relative velocity).
#include <cmath>

#include "engine/hydro/morison.hpp"
#include "tests/testing/closeness.hpp"

namespace bh = basintwin::hydro;
namespace bb = basintwin::body;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRho = 1000.0, kG = 9.81;
// Finite differences with 1e-5 m / 1e-5 rad steps of a model whose volume is exactly
// quadratic in the offsets: truncation ~1e-10 relative; 1e-7 allows for round-off.
constexpr double kStiffnessRel = 1e-7;
// Closed-form loads of the model itself: round-off only.
constexpr double kExactRel = 1e-12;

struct Column {
  double x, y, d;
};
const Column kColumns[] = {
    {-1.6, 0.0, 0.4}, {0.8, 1.3856, 0.4}, {0.8, -1.3856, 0.4}, {0.0, 0.0, 0.25}};
constexpr double kDraft = 0.3, kFreeboard = 0.25, kPlateD = 0.8, kPlateT = 0.02, kBraceD = 0.06;

bh::MorisonParams semi() {
  bh::MorisonParams p;
  for (const auto& c : kColumns) {
    bh::MemberParams m;
    m.end_a = Vector3d(c.x, c.y, -kDraft);
    m.end_b = Vector3d(c.x, c.y, kFreeboard);
    m.diameter = c.d;
    m.strip_length = 0.04;
    m.axial_added_mass = 0.0;
    p.members.push_back(m);
  }
  for (int i = 0; i < 3; ++i) {  // radial braces, fully submerged, horizontal
    bh::MemberParams m;
    m.end_a = Vector3d(0.0, 0.0, -0.2);
    m.end_b = Vector3d(kColumns[i].x, kColumns[i].y, -0.2);
    m.diameter = kBraceD;
    m.cap_a = m.cap_b = false;
    p.members.push_back(m);
  }
  for (int i = 0; i < 3; ++i) {
    bh::HeavePlateParams q;
    q.center = Vector3d(kColumns[i].x, kColumns[i].y, -kDraft - 0.5 * kPlateT);
    q.diameter = kPlateD;
    q.thickness = kPlateT;
    p.plates.push_back(q);
  }
  return p;
}

struct Analytic {
  double volume = 0.0, z_b = 0.0, a_wp = 0.0, ixx = 0.0, iyy = 0.0, sum_ax = 0.0;
};
Analytic analytic() {
  Analytic r;
  double vz = 0.0;
  for (const auto& c : kColumns) {
    const double a = 0.25 * kPi * c.d * c.d;
    r.volume += a * kDraft;
    vz += a * kDraft * (-0.5 * kDraft);
    r.a_wp += a;
    r.ixx += a * c.y * c.y + kPi * std::pow(c.d, 4) / 64.0;
    r.iyy += a * c.x * c.x + kPi * std::pow(c.d, 4) / 64.0;
    r.sum_ax += a * c.x;
  }
  for (int i = 0; i < 3; ++i) {
    const double v = 0.25 * kPi * kBraceD * kBraceD * std::hypot(kColumns[i].x, kColumns[i].y);
    r.volume += v;
    vz += v * -0.2;
    const double vp = 0.25 * kPi * kPlateD * kPlateD * kPlateT;
    r.volume += vp;
    vz += vp * (-kDraft - 0.5 * kPlateT);
  }
  r.z_b = vz / r.volume;
  return r;
}

bb::Wrench hydrostatic(const bh::MorisonModel& m, const bb::Pose& pose) {
  return m.loads(pose, {}, m.still_water(), {true, false, false}).hydrostatic;
}

bb::Pose rotated(const Vector3d& axis, double angle) {
  bb::Pose p;
  p.attitude = Eigen::AngleAxisd(angle, axis);
  return p;
}

// A uniform flow: the same velocity, acceleration and dynamic pressure everywhere below z = 0.
class UniformFlow final : public basintwin::waves::WaveKinematics {
 public:
  UniformFlow(Vector3d u, Vector3d a) : u_(u), a_(a) {}
  double elevation(double, double, double) const override { return 0.0; }
  Vector3d velocity(const Vector3d& p, double) const override {
    return p.z() < 0 ? u_ : Vector3d::Zero();
  }
  Vector3d acceleration(const Vector3d& p, double) const override {
    return p.z() < 0 ? a_ : Vector3d::Zero();
  }
  double dynamic_pressure(const Vector3d&, double) const override { return 0.0; }

 private:
  Vector3d u_, a_;
};

}  // namespace

TEST(Morison, DisplacedVolumeAndBuoyancyMatchTheGeometry) {
  const bh::MorisonModel model(semi());
  const Analytic an = analytic();
  Vector3d centroid;
  EXPECT_CLOSE(model.displaced_volume({}, &centroid), an.volume, kExactRel, 0.0);
  EXPECT_CLOSE(centroid.z(), an.z_b, 1e-12, 1e-15);
  const bb::Wrench w = hydrostatic(model, {});
  EXPECT_CLOSE(w.force.z(), kRho * kG * an.volume, kExactRel, 0.0);
  EXPECT_NEAR(w.force.x(), 0.0, 1e-12);
}

TEST(Morison, RestoringStiffnessMatchesTheWaterplaneIntegrals) {
  const bh::MorisonModel model(semi());
  const Analytic an = analytic();
  const double h = 1e-5;
  bb::Pose up, down;
  up.position.z() = h;
  down.position.z() = -h;
  const double k33 =
      -(hydrostatic(model, up).force.z() - hydrostatic(model, down).force.z()) / (2 * h);
  EXPECT_CLOSE(k33, kRho * kG * an.a_wp, kStiffnessRel, 0.0);
  const double k53 =
      -(hydrostatic(model, up).moment.y() - hydrostatic(model, down).moment.y()) / (2 * h);
  EXPECT_CLOSE(k53, -kRho * kG * an.sum_ax, kStiffnessRel, 1e-6);

  const double k44 = -(hydrostatic(model, rotated(Vector3d::UnitX(), h)).moment.x() -
                       hydrostatic(model, rotated(Vector3d::UnitX(), -h)).moment.x()) /
                     (2 * h);
  EXPECT_CLOSE(k44, kRho * kG * (an.ixx + an.volume * an.z_b), kStiffnessRel, 0.0);
  const double k55 = -(hydrostatic(model, rotated(Vector3d::UnitY(), h)).moment.y() -
                       hydrostatic(model, rotated(Vector3d::UnitY(), -h)).moment.y()) /
                     (2 * h);
  EXPECT_CLOSE(k55, kRho * kG * (an.iyy + an.volume * an.z_b), kStiffnessRel, 0.0);
}

TEST(Morison, BuoyancyIsIntegratedToTheDisplacedWaterline) {
  const bh::MorisonModel model(semi());
  const Analytic an = analytic();
  bb::Pose deep;
  deep.position.z() = -0.2;  // far beyond linear: columns 0.2 m deeper, plates still wet
  EXPECT_CLOSE(hydrostatic(model, deep).force.z() - hydrostatic(model, {}).force.z(),
               kRho * kG * an.a_wp * 0.2, kExactRel, 0.0);
  bb::Pose high;
  high.position.z() = kDraft + 1.0;  // out of the water: no buoyancy at all
  EXPECT_EQ(hydrostatic(model, high).force.z(), 0.0);
}

TEST(Morison, AddedMassOfACylinderAndAHeavePlate) {
  bh::MorisonParams p;
  bh::MemberParams cyl;
  cyl.end_a = Vector3d(0.0, 0.0, -1.0);
  cyl.end_b = Vector3d(0.0, 0.0, -0.2);
  cyl.diameter = 0.3;
  cyl.added_mass = 0.8;
  cyl.cap_a = cyl.cap_b = false;
  p.members.push_back(cyl);
  bh::HeavePlateParams plate;
  plate.center = Vector3d(1.0, 0.0, -1.0);
  plate.diameter = 0.6;
  plate.axial_added_mass = 0.9;
  p.plates.push_back(plate);
  const bh::MorisonModel model(p);
  const auto a = model.added_mass_matrix({}, Vector3d::Zero());
  const double a_cyl = kRho * 0.8 * 0.25 * kPi * 0.09 * 0.8;
  const double a_plate = 0.9 * kRho * 0.216 / 3.0;
  EXPECT_CLOSE(a(0, 0), a_cyl, kExactRel, 0.0);
  EXPECT_CLOSE(a(1, 1), a_cyl, kExactRel, 0.0);
  EXPECT_CLOSE(a(2, 2), a_plate, kExactRel, 0.0);
  // Moment arms: the cylinder's centre at z = -0.6 couples surge and pitch, the plate at
  // x = 1 couples heave and pitch: A15 = z_c A11, A35 = -x_p A33, A55 = z^2 A11 + x^2 A33.
  EXPECT_CLOSE(a(0, 4), -0.6 * a_cyl, kExactRel, 1e-12);
  EXPECT_CLOSE(a(2, 4), -1.0 * a_plate, kExactRel, 1e-12);
  // A strip's own rotary inertia is neglected (slender strips); A55 from arms only.
  const double a55_strips = [&] {
    double s = 0.0;
    const int n = 16;  // 0.8 m at 0.05 m strips
    for (int j = 0; j < n; ++j) {
      const double z = -1.0 + 0.05 * (j + 0.5);
      s += a_cyl / n * z * z;
    }
    return s;
  }();
  EXPECT_CLOSE(a(4, 4), a55_strips + a_plate, 1e-12, 0.0);
  EXPECT_TRUE((a - a.transpose()).cwiseAbs().maxCoeff() < 1e-12);

  // Uniformly accelerating fluid: Morison inertia rho V (Cp + Ca) a on the cylinder and
  // (rho V + A) a on the plate.
  const UniformFlow flow(Vector3d::Zero(), Vector3d(0.5, 0.0, 0.2));
  bh::FluidSamples s;
  model.sample(&flow, {}, 0.0, s);
  const auto l = model.loads({}, {}, s, {false, true, false}).fluid_inertia;
  const double v_cyl = 0.25 * kPi * 0.09 * 0.8;
  EXPECT_CLOSE(l.force.x(), kRho * v_cyl * 1.8 * 0.5, kExactRel, 0.0);
  EXPECT_CLOSE(l.force.z(), (kRho * 0.25 * kPi * 0.36 * 0.01 + a_plate) * 0.2, kExactRel, 0.0);
}

TEST(Morison, QuadraticDragOnTheRelativeVelocity) {
  bh::MorisonParams p;
  bh::MemberParams cyl;
  cyl.end_a = Vector3d(0.0, 0.0, -1.0);
  cyl.end_b = Vector3d(0.0, 0.0, -0.2);
  cyl.diameter = 0.3;
  cyl.drag = 1.1;
  p.members.push_back(cyl);
  const bh::MorisonModel model(p);
  const double expected = 0.5 * kRho * 1.1 * 0.3 * 0.8 * 0.25 * 0.25;
  const UniformFlow current(Vector3d(0.25, 0.0, 0.0), Vector3d::Zero());
  bh::FluidSamples s;
  model.sample(&current, {}, 0.0, s);
  EXPECT_CLOSE(model.loads({}, {}, s).drag.force.x(), expected, kExactRel, 0.0);
  // The body towed at -u through still water feels the same force.
  bb::Twist tow;
  tow.linear.x() = -0.25;
  EXPECT_CLOSE(model.loads({}, tow, model.still_water()).drag.force.x(), expected, kExactRel, 0.0);
  // Doubling the speed quadruples the drag.
  tow.linear.x() = -0.5;
  EXPECT_CLOSE(model.loads({}, tow, model.still_water()).drag.force.x(), 4.0 * expected, kExactRel,
               0.0);
}

TEST(Morison, InvalidMembersAreNamed) {
  bh::MorisonParams p;
  bh::MemberParams m;
  m.name = "tank";
  m.diameter = -0.1;
  p.members.push_back(m);
  try {
    bh::MorisonModel model(p);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("members[0] (tank).diameter = -0.1"), std::string::npos)
        << e.what();
  }
}

// ---------------------------------------------------------------------------------------
// The wave pressure on the wetted surface (docs/floater.md, "Wave pressure"). The reference
// is the Froude-Krylov integral of the total pressure p = -rho g z + p_d over the
// instantaneous wetted surface (Newman 1977, Marine Hydrodynamics, section 4.17; Faltinsen
// 1990, Sea Loads on Ships and Offshore Structures, section 2.6): with Gauss's theorem and
// p = 0 on the free surface, a closed body takes rho g V(eta) e_z + rho V a, and a fixed
// truncated vertical column takes only the pressure on its bottom, (rho g d + p_d(-d)) A.
namespace {

// A water level raised uniformly by eta0 and at rest: p = rho g (eta0 - z), p_d = rho g eta0
// below the surface. The long-wave (hydrostatic) limit of any wave.
class RaisedLevel final : public basintwin::waves::WaveKinematics {
 public:
  explicit RaisedLevel(double eta0) : eta0_(eta0) {}
  double elevation(double, double, double) const override { return eta0_; }
  Vector3d velocity(const Vector3d&, double) const override { return Vector3d::Zero(); }
  Vector3d acceleration(const Vector3d&, double) const override { return Vector3d::Zero(); }
  double dynamic_pressure(const Vector3d& p, double) const override {
    return p.z() < eta0_ ? kRho * kG * eta0_ : 0.0;
  }

 private:
  double eta0_;
};

// A linear (Airy) wave of amplitude a and period T along +x in depth h, Wheeler-stretched
// above the still water level, written out here from the textbook (Dean & Dalrymple 1991,
// Water Wave Mechanics, chapter 4) so that the loads are checked against kinematics that the
// engine's wave model did not produce: eta = a cos(k x - w t), p_d = rho g a cosh k(h + z') /
// cosh kh cos(k x - w t), z' = h (z - eta) / (h + eta).
class Airy final : public basintwin::waves::WaveKinematics {
 public:
  Airy(double a, double period, double h) : a_(a), w_(2.0 * kPi / period), h_(h) {
    k_ = w_ * w_ / kG;  // Newton on w^2 = g k tanh kh from the deep-water guess
    for (int i = 0; i < 50; ++i) {
      const double t = std::tanh(k_ * h_);
      k_ -= (kG * k_ * t - w_ * w_) / (kG * t + kG * k_ * h_ * (1.0 - t * t));
    }
  }
  double k() const { return k_; }
  double elevation(double x, double, double t) const override {
    return a_ * std::cos(k_ * x - w_ * t);
  }
  Vector3d velocity(const Vector3d& p, double t) const override {
    const double s = stretched(p, t);
    if (s > 0.0) return Vector3d::Zero();
    const double th = k_ * p.x() - w_ * t, sh = std::sinh(k_ * h_);
    return a_ * w_ / sh *
           Vector3d(std::cosh(k_ * (h_ + s)) * std::cos(th), 0.0,
                    std::sinh(k_ * (h_ + s)) * std::sin(th));
  }
  Vector3d acceleration(const Vector3d& p, double t) const override {
    const double s = stretched(p, t);
    if (s > 0.0) return Vector3d::Zero();
    const double th = k_ * p.x() - w_ * t, sh = std::sinh(k_ * h_);
    return a_ * w_ * w_ / sh *
           Vector3d(std::cosh(k_ * (h_ + s)) * std::sin(th), 0.0,
                    -std::sinh(k_ * (h_ + s)) * std::cos(th));
  }
  double dynamic_pressure(const Vector3d& p, double t) const override {
    const double s = stretched(p, t);
    if (s > 0.0) return 0.0;
    return kRho * kG * a_ * std::cosh(k_ * (h_ + s)) / std::cosh(k_ * h_) *
           std::cos(k_ * p.x() - w_ * t);
  }

 private:
  // Wheeler's stretched coordinate z' (> 0 above the surface).
  double stretched(const Vector3d& p, double t) const {
    const double eta = elevation(p.x(), p.y(), t);
    return p.z() > eta ? 1.0 : h_ * (p.z() - eta) / (h_ + eta);
  }
  double a_, w_, h_, k_ = 0.0;
};

bh::MemberParams vertical_column(double x, double d, double bottom, double top) {
  bh::MemberParams m;
  m.name = "column";
  m.end_a = Vector3d(x, 0.0, bottom);
  m.end_b = Vector3d(x, 0.0, top);
  m.diameter = d;
  m.drag = 0.0;
  m.strip_length = 0.05;
  return m;
}

bb::Wrench wave_loads(const bh::MorisonModel& model, const basintwin::waves::WaveKinematics& w,
                      double t, bh::HydroLoads* parts = nullptr) {
  bh::FluidSamples s = model.still_water();
  model.sample(&w, {}, t, s);  // twice: the first call places the crossing strips
  model.sample(&w, {}, t, s);
  const bh::HydroLoads l = model.loads({}, {}, s);
  if (parts != nullptr) *parts = l;
  return l.total();
}

// Every formula below is evaluated with the same kinematics at the same points as the model:
// the agreement is to round-off.
constexpr double kPressureRel = 1e-12;

}  // namespace

// Archimedes: in a uniformly raised level, any closed body (capped columns through the
// surface, an inclined capped column, submerged braces, heave plates) carries exactly the
// still-water hydrostatics of the same body lowered by eta0: force and moment.
TEST(MorisonWavePressure, RaisedLevelLoadsEqualTheLoweredBodysHydrostatics) {
  bh::MorisonParams p = semi();
  bh::MemberParams inclined;
  inclined.name = "inclined";
  inclined.end_a = Vector3d(2.5, 0.5, -0.6);
  inclined.end_b = Vector3d(2.9, 0.6, 0.4);  // about 23 deg from the vertical
  inclined.diameter = 0.2;
  inclined.strip_length = 0.03;
  p.members.push_back(inclined);
  const bh::MorisonModel model(p);
  for (double eta0 : {0.037, -0.052, 0.11}) {
    bh::HydroLoads parts;
    const bb::Wrench raised = wave_loads(model, RaisedLevel(eta0), 0.0, &parts);
    bb::Pose lowered;
    lowered.position.z() = -eta0;
    const bb::Wrench expected = hydrostatic(model, lowered);
    for (int i = 0; i < 3; ++i) {
      EXPECT_CLOSE(raised.force(i), expected.force(i), kPressureRel, 1e-9) << eta0 << " F" << i;
      EXPECT_CLOSE(raised.moment(i), expected.moment(i), kPressureRel, 1e-9) << eta0 << " M" << i;
    }
    // Split by physics: the still-water pressure on the wetted surface does not see eta0 on a
    // vertical column; the whole change is the wave's pressure.
    EXPECT_GT(std::abs(parts.fluid_inertia.force.z()), 1.0);
  }
}

// The pitch moment of an inclined member cut by the surface, against the closed-form
// centroid of a cylinder cut by an oblique plane: wetted axis length L_w, volume A L_w,
// centroid off the axis by -I tan(alpha) / (A L_w) toward the low side and along it at
// L_w / 2 + I tan^2(alpha) / (2 A L_w) from the bottom cap (I = pi r^4 / 4).
TEST(MorisonWavePressure, InclinedMemberMomentIsThatOfTheObliquelyCutCylinder) {
  const double d = 0.3, r = 0.5 * d, alpha = 0.35, zb = -0.8, len = 1.6;
  bh::MemberParams m;
  m.end_a = Vector3d(0.4, 0.0, zb);
  m.end_b = m.end_a + len * Vector3d(std::sin(alpha), 0.0, std::cos(alpha));
  m.diameter = d;
  m.strip_length = 0.04;
  bh::MorisonParams p;
  p.members.push_back(m);
  const bh::MorisonModel model(p);
  const bb::Wrench w = hydrostatic(model, {});
  const double area = kPi * r * r, inertia = kPi * std::pow(r, 4) / 4.0;
  const double lw = -zb / std::cos(alpha);
  const Vector3d e(std::sin(alpha), 0.0, std::cos(alpha));
  const Vector3d up_side(std::cos(alpha), 0.0, -std::sin(alpha));  // normal to e, rising
  const Vector3d centroid =
      m.end_a + (0.5 * lw + inertia * std::pow(std::tan(alpha), 2) / (2.0 * area * lw)) * e +
      inertia * std::tan(alpha) / (area * lw) * up_side;
  const double buoyancy = kRho * kG * area * lw;
  EXPECT_CLOSE(w.force.z(), buoyancy, kExactRel, 0.0);
  EXPECT_CLOSE(w.moment.y(), -centroid.x() * buoyancy, kExactRel, 0.0);
  EXPECT_NEAR(w.moment.x(), 0.0, 1e-9);
}

// A fixed capped column through the surface in an Airy wave: the only vertical load is the
// pressure on its bottom, Fz = rho g A d + p_d(-d) A, whatever the period, draft and phase;
// the same column open-ended has no end pressure (its end is closed by another part of the
// body, which carries it): Fz = rho g A d.
TEST(MorisonWavePressure, CappedColumnTakesOnlyItsBottomPressure) {
  const double d = 0.2, top = 0.5, h = 3.0, x = 0.3;
  for (double period : {1.0, 1.5, 2.5, 6.0}) {
    for (double draft : {0.4, 1.5}) {
      const Airy wave(0.05, period, h);
      const double area = 0.25 * kPi * d * d;
      bh::MorisonParams capped;
      capped.members.push_back(vertical_column(x, d, -draft, top));
      bh::MorisonParams open = capped;
      open.members[0].cap_a = false;
      const bh::MorisonModel capped_model(capped), open_model(open);
      for (double t : {0.0, 0.17, 0.41, 0.77}) {
        const double p_bottom = wave.dynamic_pressure(Vector3d(x, 0.0, -draft), t);
        bh::HydroLoads parts;
        const bb::Wrench w = wave_loads(capped_model, wave, t, &parts);
        EXPECT_CLOSE(w.force.z(), kRho * kG * area * draft + p_bottom * area, kPressureRel, 1e-10)
            << "T " << period << " draft " << draft << " t " << t;
        EXPECT_CLOSE(parts.hydrostatic.force.z(), kRho * kG * area * draft, kPressureRel, 1e-10);
        EXPECT_CLOSE(parts.fluid_inertia.force.z(), p_bottom * area, kPressureRel, 1e-10);
        EXPECT_CLOSE(wave_loads(open_model, wave, t).force.z(), kRho * kG * area * draft,
                     kPressureRel, 1e-10);
      }
    }
  }
}

// A heave plate under a capped column (the column's bottom on the plate's top face): the
// column's bottom pressure on its own section plus the plate's buoyancy, Froude-Krylov and
// diffraction inertia on the vertical acceleration at its centre.
TEST(MorisonWavePressure, HeavePlateUnderAColumn) {
  const double d = 0.3, draft = 0.46, plate_d = 0.9, plate_t = 0.02, h = 3.0;
  bh::MorisonParams p;
  p.members.push_back(vertical_column(0.0, d, -draft, 0.3));
  bh::HeavePlateParams plate;
  plate.center = Vector3d(0.0, 0.0, -draft - 0.5 * plate_t);
  plate.diameter = plate_d;
  plate.thickness = plate_t;
  plate.axial_drag = 0.0;
  plate.axial_added_mass = 1.0;
  p.plates.push_back(plate);
  const bh::MorisonModel model(p);
  const double area = 0.25 * kPi * d * d, plate_v = 0.25 * kPi * plate_d * plate_d * plate_t;
  const double plate_a = kRho * std::pow(plate_d, 3) / 3.0;
  for (double period : {1.5, 2.25, 8.0}) {
    const Airy wave(0.05, period, h);
    for (double t : {0.0, 0.3, 0.9}) {
      const double p_bottom = wave.dynamic_pressure(Vector3d(0.0, 0.0, -draft), t);
      const double az = wave.acceleration(plate.center, t).z();
      const double expected =
          kRho * kG * (area * draft + plate_v) + p_bottom * area + (kRho * plate_v + plate_a) * az;
      EXPECT_CLOSE(wave_loads(model, wave, t).force.z(), expected, kPressureRel, 1e-10)
          << "T " << period << " t " << t;
    }
  }
}

// A fully submerged vertical cylinder capped at both ends: Fz = rho g V + (p_d(z1) - p_d(z2)) A.
TEST(MorisonWavePressure, SubmergedCylinderTakesThePressureDifferenceOfItsCaps) {
  const double d = 0.25, z1 = -1.4, z2 = -0.3, h = 3.0;
  bh::MorisonParams p;
  p.members.push_back(vertical_column(0.2, d, z1, z2));
  p.members[0].axial_added_mass = 0.0;
  const bh::MorisonModel model(p);
  const double area = 0.25 * kPi * d * d;
  for (double period : {1.2, 2.0, 5.0}) {
    const Airy wave(0.04, period, h);
    for (double t : {0.0, 0.5, 1.1}) {
      const double dp = wave.dynamic_pressure(Vector3d(0.2, 0.0, z1), t) -
                        wave.dynamic_pressure(Vector3d(0.2, 0.0, z2), t);
      EXPECT_CLOSE(wave_loads(model, wave, t).force.z(), kRho * kG * area * (z2 - z1) + dp * area,
                   kPressureRel, 1e-10);
    }
  }
}

// An inclined capped column through the surface in an Airy wave, against the Froude-Krylov
// integral written out along its axis: buoyancy rho g A L_w(eta) at the oblique cut's
// centroid, the transverse pressure gradient rho A a_n on each wetted section, and along the
// axis the pressure on the bottom cap less the pressure where the axis leaves the water,
// rho g eta A. The reference integrates a_n by Gauss-Legendre over the wetted axis at the
// exact waterline; the model takes a_n at 1 cm strip centres (midpoint rule, (k ds)^2 / 24
// ~ 1e-5) and eta at the cut strip's centroid rather than at the waterline, up to half a strip
// away (k ds / 2 ~ 1 % of the wave's slope term; measured 8e-4 of rho g A a at most): 2e-3 of
// the wave's pressure force scale rho g A a, and that times 1 m for the moment.
constexpr double kAxisIntegralRel = 2e-3;
TEST(MorisonWavePressure, InclinedColumnInAWaveMatchesTheAxisIntegral) {
  const double d = 0.2, alpha = 0.3, zb = -1.0, len = 1.6, h = 3.0;
  const Vector3d e(std::sin(alpha), 0.0, std::cos(alpha));
  bh::MemberParams m;
  m.end_a = Vector3d(0.1, 0.0, zb);
  m.end_b = m.end_a + len * e;
  m.diameter = d;
  m.drag = 0.0;
  m.added_mass = 0.0;
  m.axial_added_mass = 0.0;
  m.strip_length = 0.01;
  bh::MorisonParams p;
  p.members.push_back(m);
  const bh::MorisonModel model(p);
  const double area = 0.25 * kPi * d * d, inertia = kPi * std::pow(d, 4) / 64.0;
  const double tan_a = std::tan(alpha);
  const Vector3d up_side(std::cos(alpha), 0.0, -std::sin(alpha));
  static const double gx[] = {-0.9739065285171717, -0.8650633666889845, -0.6794095682990244,
                              -0.4333953941292472, -0.1488743389816312, 0.1488743389816312,
                              0.4333953941292472,  0.6794095682990244,  0.8650633666889845,
                              0.9739065285171717};
  static const double gw[] = {0.0666713443086881, 0.1494513499404061, 0.2190863625659214,
                              0.2692667193099741, 0.2955242247147529, 0.2955242247147529,
                              0.2692667193099741, 0.2190863625659214, 0.1494513499404061,
                              0.0666713443086881};
  double largest_fx = 0.0;
  for (double period : {1.5, 3.0}) {
    const Airy wave(0.05, period, h);
    for (double t : {0.0, 0.4, 0.9}) {
      // The waterline: the axis point where z = eta(x), by bisection.
      double lo = 0.0, hi = len;
      for (int i = 0; i < 200; ++i) {
        const double s = 0.5 * (lo + hi);
        const Vector3d q = m.end_a + s * e;
        (q.z() < wave.elevation(q.x(), 0.0, t) ? lo : hi) = s;
      }
      const double lw = 0.5 * (lo + hi);
      const Vector3d wl = m.end_a + lw * e;
      const double eta = wl.z();
      Vector3d force = kRho * kG * area * lw * Vector3d::UnitZ();
      const Vector3d c_b = m.end_a + (0.5 * lw + inertia * tan_a * tan_a / (2.0 * area * lw)) * e +
                           inertia * tan_a / (area * lw) * up_side;
      Vector3d moment = c_b.cross(kRho * kG * area * lw * Vector3d::UnitZ());
      for (int j = 0; j < 10; ++j) {
        const double s = 0.5 * lw * (gx[j] + 1.0);
        const Vector3d q = m.end_a + s * e;
        const Vector3d acc = wave.acceleration(q, t);
        const Vector3d f = kRho * area * (acc - acc.dot(e) * e) * 0.5 * lw * gw[j];
        force += f;
        moment += q.cross(f);
      }
      const Vector3d cap = wave.dynamic_pressure(m.end_a, t) * area * e;
      const Vector3d top = -kRho * kG * eta * area * e;
      force += cap + top;
      moment += m.end_a.cross(cap) + wl.cross(top);
      const bb::Wrench w = wave_loads(model, wave, t);
      const double tol = kAxisIntegralRel * kRho * kG * area * 0.05;
      EXPECT_NEAR(w.force.x(), force.x(), tol) << "T " << period << " t " << t;
      EXPECT_NEAR(w.force.z(), force.z(), tol) << "T " << period << " t " << t;
      EXPECT_NEAR(w.moment.y(), moment.y(), tol * 1.0) << "T " << period << " t " << t;
      largest_fx = std::max(largest_fx, std::abs(force.x()));
    }
  }
  // The wave's load is not small beside the tolerance: the check can fail.
  EXPECT_GT(largest_fx, 100.0 * kAxisIntegralRel * kRho * kG * 0.25 * kPi * d * d * 0.05);
}

// A submerged level pontoon tilted by a hair: its strips' lengths do not sum to the member's
// length exactly, which once made it look cut by the surface with a lid of A / 1e-7 (and the
// OC4 equilibrium stalled on the resulting Jacobian). A member lying almost level in the surface
// stays bounded too. Reference: the buoyancy rho g V of the wholly submerged member.
TEST(MorisonWavePressure, LevelMembersHaveNoSpuriousWaterline) {
  bh::MorisonParams p;
  bh::MemberParams pontoon;
  pontoon.end_a = Vector3d(-0.3, 0.1, -0.34);
  pontoon.end_b = Vector3d(0.37, 0.2, -0.34);
  pontoon.diameter = 0.032;
  pontoon.strip_length = 0.04;
  p.members.push_back(pontoon);
  const bh::MorisonModel model(p);
  const double volume = 0.25 * kPi * 0.032 * 0.032 * (pontoon.end_b - pontoon.end_a).norm();
  for (double tilt : {1e-7, -3e-7, 2e-6}) {
    const bb::Wrench w = hydrostatic(model, rotated(Vector3d::UnitY(), tilt));
    EXPECT_CLOSE(w.force.z(), kRho * kG * volume, 1e-9, 0.0) << tilt;
    EXPECT_LT(w.moment.norm(), 10.0 * kRho * kG * volume) << tilt;
  }
  // Lying in the surface, 1 mrad from level, half wet: finite, and no larger than the
  // buoyancy of the whole member with its moment arm.
  bh::MorisonParams q;
  bh::MemberParams level = pontoon;
  level.end_a.z() = level.end_b.z() = 0.0;
  q.members.push_back(level);
  const bh::MorisonModel surface_model(q);
  const bb::Wrench w = hydrostatic(surface_model, rotated(Vector3d::UnitY(), 1e-3));
  EXPECT_TRUE(std::isfinite(w.force.z()) && std::isfinite(w.moment.norm()));
  EXPECT_LT(std::abs(w.force.z()), 2.0 * kRho * kG * volume);
  EXPECT_LT(w.moment.norm(), 2.0 * kRho * kG * volume * 0.7);
}
