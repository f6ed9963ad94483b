// Static offset tests and mooring-only runs (engine/sim/mooring_stiffness.hpp,
// engine/sim/driver_run.hpp, docs/drivers.md):
//  - one line of the OC4 DeepCwind mooring at 1:50 (no series spring) pulled to a sweep of
//    surge offsets: at every offset its fairlead force matches the analytic elastic catenary
//    with seabed contact (Irvine 1981; engine/mooring/catenary.hpp, the reference the mooring
//    tests use), within the lumped-mass discretisation error;
//  - the same line in a mooring-only run driven slowly in surge follows the catenary too;
//  - the paper floater's mooring (tetrasub-1to40): its stiffness matrix is symmetric and
//    positive definite, and its surge stiffness equals the slope of its offset sweep.
#include <Eigen/Eigenvalues>
#include <cmath>
#include <iostream>
#include <numbers>

#include "engine/cases/catalog.hpp"
#include "engine/floaters/catalog.hpp"
#include "engine/mooring/catenary.hpp"
#include "engine/sim/driver_run.hpp"
#include "engine/sim/mooring_stiffness.hpp"
#include "tests/testing/closeness.hpp"

namespace bs = basintwin::sim;
namespace bc = basintwin::cases;
namespace bf = basintwin::floaters;
namespace bm = basintwin::mooring;
using Eigen::Vector3d;

namespace {

constexpr double kPi = std::numbers::pi;

// OC4 DeepCwind line at 1:50 (lengths / 50, mass per length / 50^2, EA / 50^3), as in
// engine/mooring/catenary_test.cpp, in a basin of its own 4 m depth.
struct Oc4Line {
  double length = 835.35 / 50.0;
  double mass_per_length = 113.35 / 2500.0;
  double diameter = 0.0766 / 50.0;
  double ea = 753.6e6 / 125000.0;
  double depth = 200.0 / 50.0;
  double horizontal_span = (837.6 - 40.868) / 50.0;
  double fairlead_z = -14.0 / 50.0;
  double wet_weight() const {
    return (mass_per_length - 1000.0 * kPi * diameter * diameter / 4.0) * 9.81;
  }
};

// A floater whose only job is to carry one OC4 line (fairlead at its origin, depth 0.28 m),
// in a 40 m x 40 m x 4 m basin, held at its design pose.
bc::CaseSpec one_line_case(const std::string& driver) {
  auto parsed = bc::Catalog::builtin().parse(R"({"name": "one-line", "wave": {"type": "still"},
      "basin": {"id": "oc4-basin", "width": 40, "length": 40, "depth": 4,
                "floater_position": {"x": 25, "y": 20}, "gauges": [{"name": "G1", "x": 25, "y": 20}]},
      "floater": "tetrasub-1to40", "duration": 30, "output_rate_hz": 20,
      "driver": )" + driver + "}");
  EXPECT_TRUE(parsed.ok()) << parsed.message();
  return *parsed.value;
}

bf::FloaterSpec one_line_floater(int segments) {
  const Oc4Line c;
  bf::FloaterSpec f;
  f.id = "one-line";
  f.body.mass = 10.0;
  f.body.inertia = Vector3d(1.0, 1.0, 1.0).asDiagonal();
  basintwin::hydro::MemberParams m;
  m.end_a = Vector3d(0.0, 0.0, -0.5);
  m.end_b = Vector3d(0.0, 0.0, 0.2);
  f.members.push_back(m);
  bf::MooringLineSpec l;
  l.name = "ML1";
  l.anchor_offset = Eigen::Vector2d(-c.horizontal_span, 0.0);
  l.fairlead = Vector3d(0.0, 0.0, c.fairlead_z);
  l.line.length = c.length;
  l.line.mass_per_length = c.mass_per_length;
  l.line.diameter = c.diameter;
  l.line.axial_stiffness = c.ea;
  l.line.segments = segments;
  f.lines.push_back(l);
  return f;
}

bm::CatenarySolution catenary_at(double span) {
  const Oc4Line c;
  const bm::CatenaryProblem p{span, c.depth + c.fairlead_z, c.length, c.wet_weight(), c.ea, true};
  return bm::solve_catenary(p);
}

}  // namespace

// Lumped-mass line against the continuous catenary with seabed contact: the mooring tests
// measured 2.6e-3 at N = 20 and 1e-4 at N = 80 (the touchdown point falling between nodes
// dominates on the bed). At N = 80 this sweep measured 4.0e-4 at worst, on the slackest
// offset (8 m on the bed); the bound is 6e-4 on H, V and the tension at every offset.
constexpr double kCatenaryRelN80 = 6e-4;

TEST(StaticOffsets, OneLineMatchesTheElasticCatenaryAtEveryOffset) {
  const Oc4Line c;
  const bc::CaseSpec spec = one_line_case(R"({"mode": "fixed", "datum": "design"})");
  bs::OffsetSweepOptions o;
  o.offsets_m = {-0.6, -0.3, -0.1, 0.0, 0.1, 0.2, 0.35, 0.5};
  const bs::MooringStiffness k = bs::mooring_stiffness(spec, one_line_floater(80), o);
  int checked = 0;
  double worst = 0.0;
  for (const bs::StaticOffset& s : k.sweep) {
    if (s.dof != 0) continue;
    const bm::CatenarySolution cat = catenary_at(c.horizontal_span + s.offset);
    ASSERT_TRUE(cat.converged) << cat.message;
    // The line pulls the fairlead toward the anchor (-x) and down (-z).
    const double h = -s.load[0], v = -s.load[2];
    EXPECT_CLOSE(h, cat.horizontal_tension, kCatenaryRelN80, 0.0) << "surge " << s.offset;
    EXPECT_CLOSE(v, cat.fairlead_vertical, kCatenaryRelN80, 0.0) << "surge " << s.offset;
    EXPECT_CLOSE(s.tensions[0], cat.fairlead_tension(), kCatenaryRelN80, 0.0)
        << "surge " << s.offset;
    worst = std::max({worst, std::abs(h / cat.horizontal_tension - 1.0),
                      std::abs(v / cat.fairlead_vertical - 1.0)});
    ++checked;
  }
  EXPECT_EQ(checked, 8);
  std::cout << "measured: worst relative H/V error over the sweep " << worst << "\n";
  // The sweep spans slack (touchdown far out) to lifted off the bed.
  EXPECT_GT(catenary_at(c.horizontal_span - 0.6).grounded_length, 4.0);
  EXPECT_EQ(catenary_at(c.horizontal_span + 0.5).grounded_length, 0.0);
}

// A mooring-only run driven in surge with a 30 s period: the line's own dynamics (drag and
// inertia at 0.02 m/s fairlead speed) stay below 1 % of the catenary tension.
constexpr double kQuasiStaticRel = 1e-2;

TEST(MooringOnly, SlowSurgeFollowsTheCatenary) {
  const Oc4Line c;
  const bc::CaseSpec spec = one_line_case(
      R"({"mode": "mooring_only", "datum": "design", "node_positions": true,
          "motion": {"type": "sinusoid", "dof": "surge", "amplitude": 0.1, "period": 30, "ramp": 5}})");
  const bs::RunOutput out = bs::run_driven(spec, one_line_floater(40));
  const auto* tension = out.find("tension.ML1");
  const auto* surge = out.find("surge");
  ASSERT_NE(tension, nullptr);
  ASSERT_NE(surge, nullptr);
  EXPECT_EQ(out.find("force.Fx"), nullptr);  // no hydrodynamic body
  ASSERT_NE(out.find("mooring.Fx"), nullptr);
  ASSERT_NE(out.find("node.ML1.40.x"), nullptr);
  double worst = 0.0;
  for (std::size_t i = 0; i < tension->size(); ++i) {
    const bm::CatenarySolution cat = catenary_at(c.horizontal_span + (*surge)[i]);
    worst = std::max(worst, std::abs((*tension)[i] / cat.fairlead_tension() - 1.0));
  }
  std::cout << "measured: worst relative tension error against the quasi-static catenary " << worst
            << "\n";
  EXPECT_LT(worst, kQuasiStaticRel);
  // The last node is the fairlead.
  const double x_end = out.find("node.ML1.40.x")->back();
  EXPECT_NEAR(x_end, 25.0 + surge->back(), 1e-9);
}

TEST(MooringStiffness, PaperMooringIsSymmetricPositiveDefiniteAndMatchesItsSweep) {
  const bc::CaseSpec spec = *bc::Catalog::builtin().find_case("F11");
  const bf::FloaterSpec* f = bf::find_builtin_floater("tetrasub-1to40");
  ASSERT_NE(f, nullptr);
  bs::OffsetSweepOptions o;
  o.offsets_m = {-0.002, 0.0, 0.002};
  o.offsets_deg = {-0.1, 0.0, 0.1};
  const bs::MooringStiffness k = bs::mooring_stiffness(spec, *f, o);
  const basintwin::body::Matrix6d& m = k.stiffness;
  std::cout << "measured: stiffness matrix\n" << m << "\n";
  const double scale = m.cwiseAbs().maxCoeff();
  const double asym = (m - m.transpose()).cwiseAbs().maxCoeff();
  std::cout << "measured: max |K - K^T| / max |K| = " << asym / scale << "\n";
  // Translations and translation-rotation couplings are symmetric (the lines are
  // conservative) to the finite-difference error, ~1e-8 of the largest entry.
  constexpr double kSymmetryRel = 1e-6;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      if (i >= 3 && j >= 3) continue;
      EXPECT_NEAR(m(i, j), m(j, i), kSymmetryRel * scale) << i << "," << j;
    }
  }
  // Rotations about fixed basin axes of a body whose lines alone are not in equilibrium (their
  // moment M0 about P is held by the hydrostatics) add the load-stiffness term -[F]x[r]x per
  // fairlead, whose antisymmetric part is exactly [M0]x / 2 (with [a]x[b]x - [b]x[a]x =
  // [a x b]x). So the rotational block is symmetric up to that known term, and K minus it is
  // the symmetric stiffness of the lines' potential.
  const Vector3d m0 = k.datum_load.tail<3>();
  const Eigen::Matrix3d anti =
      0.5 * (m.bottomRightCorner<3, 3>() - m.bottomRightCorner<3, 3>().transpose());
  std::cout << "measured: datum moment " << m0.transpose() << " N m\n";
  EXPECT_LT((anti - 0.5 * basintwin::body::skew(m0)).cwiseAbs().maxCoeff(), kSymmetryRel * scale);
  basintwin::body::Matrix6d sym = m;
  sym.bottomRightCorner<3, 3>() -= 0.5 * basintwin::body::skew(m0);
  EXPECT_LT((sym - sym.transpose()).cwiseAbs().maxCoeff(), kSymmetryRel * scale);
  EXPECT_LT((sym - bs::symmetric_stiffness(k)).cwiseAbs().maxCoeff(), 1e-12 * scale);
  Eigen::SelfAdjointEigenSolver<basintwin::body::Matrix6d> eig(sym);
  std::cout << "measured: eigenvalues " << eig.eigenvalues().transpose() << "\n";
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  // Surge stiffness against the slope of the sweep's surge restoring force.
  double fx_plus = 0.0, fx_minus = 0.0;
  for (const auto& s : k.sweep) {
    if (s.dof == 0 && s.offset > 0) fx_plus = s.restoring[0];
    if (s.dof == 0 && s.offset < 0) fx_minus = s.restoring[0];
  }
  const double slope = -(fx_plus - fx_minus) / 0.004;
  std::cout << "measured: K11 " << m(0, 0) << " N/m, sweep slope " << slope << " N/m\n";
  EXPECT_CLOSE(m(0, 0), slope, 1e-3, 0.0);
}
