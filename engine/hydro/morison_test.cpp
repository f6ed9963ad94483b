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
