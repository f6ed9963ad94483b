// The analytic elastic catenary and the lumped-mass line at rest against it.
//
// Sources:
//  - Irvine, H. M. (1981), Cable Structures, MIT Press, ch. 2: the elastic catenary with and
//    without seabed contact (the form of MAP++ and MoorDyn's Catenary routine).
//  - The classical inextensible catenary between supports at equal height (e.g. Irvine
//    1981 eq. 2.5): L = 2 (H / w) sinh(w l / (2 H)), V = w L / 2.
//  - The OC4 DeepCwind mooring line (Robertson et al. 2014, NREL/TP-5000-60601, table 4-1:
//    L = 835.35 m, w = 113.35 kg/m, d = 0.0766 m, EA = 753.6 MN, depth 200 m, anchor
//    radius 837.6 m, fairlead radius 40.868 m at 14 m draft), Froude-scaled to 1:50.
#include "engine/mooring/catenary.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/mooring/line.hpp"
#include "tests/testing/closeness.hpp"

namespace basintwin::mooring {
namespace {

using Eigen::Vector3d;

// The analytic solver runs Newton to machine precision on a smooth 2x2 system.
constexpr double kAnalyticRel = 1e-9;

// OC4 DeepCwind line at 1:50 (lengths / 50, mass per length / 50^2, EA / 50^3).
struct Oc4Line {
  double length = 835.35 / 50.0;
  double mass_per_length = 113.35 / 2500.0;
  double diameter = 0.0766 / 50.0;
  double ea = 753.6e6 / 125000.0;
  double depth = 200.0 / 50.0;
  double horizontal_span = (837.6 - 40.868) / 50.0;
  double fairlead_z = -14.0 / 50.0;
};

double wet_weight(const Oc4Line& c, double rho = 1000.0, double g = 9.81) {
  return (c.mass_per_length - rho * std::numbers::pi * c.diameter * c.diameter / 4.0) * g;
}

TEST(Catenary, InextensibleLimitMatchesTheClassicalCatenary) {
  // Supports at equal height, span 8 m, length 10 m: solve L = 2 (H/w) sinh(w l / 2H) for H
  // by bisection, independently of the solver under test.
  const double w = 2.0, l = 8.0, big_l = 10.0;
  double lo = 1e-3, hi = 1e3;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double len = 2.0 * mid / w * std::sinh(w * l / (2.0 * mid));
    (len > big_l ? lo : hi) = mid;
  }
  CatenaryProblem p{l, 0.0, big_l, w, 1e15, false};
  const CatenarySolution s = solve_catenary(p);
  ASSERT_TRUE(s.converged) << s.message;
  EXPECT_CLOSE(s.horizontal_tension, 0.5 * (lo + hi), kAnalyticRel, 0.0);
  EXPECT_CLOSE(s.fairlead_vertical, w * big_l / 2.0, kAnalyticRel, 0.0);
  EXPECT_CLOSE(s.anchor_vertical, -w * big_l / 2.0, kAnalyticRel, 0.0);
}

TEST(Catenary, NearlyWeightlessTautLineIsAnElasticBar) {
  // w -> 0: H = EA (l - L) / L exactly for a straight horizontal bar.
  const double ea = 3e5, big_l = 4.0, l = 4.01;
  CatenaryProblem p{l, 0.0, big_l, 1e-9, ea, false};
  const CatenarySolution s = solve_catenary(p);
  ASSERT_TRUE(s.converged) << s.message;
  EXPECT_CLOSE(s.horizontal_tension, ea * (l - big_l) / big_l, 1e-8, 0.0);
}

TEST(Catenary, ShapeEndsAtTheFairleadWithAndWithoutSeabed) {
  const Oc4Line c;
  for (bool seabed : {true, false}) {
    CatenaryProblem p{
        c.horizontal_span, c.depth + c.fairlead_z, c.length, wet_weight(c), c.ea, seabed};
    const CatenarySolution s = solve_catenary(p);
    ASSERT_TRUE(s.converged) << s.message;
    const Eigen::Vector2d end = catenary_point(p, s, c.length);
    EXPECT_CLOSE(end.x(), p.horizontal_span, 1e-10, 1e-12);
    EXPECT_CLOSE(end.y(), p.vertical_span, 1e-10, 1e-12);
    EXPECT_CLOSE(catenary_tension(p, s, c.length), s.fairlead_tension(), 1e-12, 0.0);
    if (seabed) {
      // The scaled OC4 line rests on the bed over a good part of its length.
      EXPECT_GT(s.grounded_length, 0.2 * c.length);
      EXPECT_EQ(s.anchor_vertical, 0.0);
    }
  }
}

TEST(Catenary, InvalidProblemNamesTheField) {
  CatenaryProblem p{1.0, 0.5, -2.0, 1.0, 1e4, false};
  try {
    solve_catenary(p);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("length = -2"), std::string::npos) << e.what();
  }
}

// Lumped-mass line at static equilibrium against the analytic catenary.
struct Comparison {
  double h_error = 0.0;      // |H_lumped - H| / H
  double v_error = 0.0;      // |V_lumped - V| / V
  double shape_error = 0.0;  // largest node distance from the analytic point / L
};

Comparison compare(int segments, bool seabed, double horizontal_span) {
  const Oc4Line c;
  LineParams lp;
  lp.length = c.length;
  lp.mass_per_length = c.mass_per_length;
  lp.diameter = c.diameter;
  lp.axial_stiffness = c.ea;
  lp.segments = segments;
  lp.anchor = Vector3d(0.0, 0.0, -c.depth);
  if (seabed) lp.seabed.depth = c.depth;
  Line line(lp);
  const Vector3d fair(horizontal_span, 0.0, c.fairlead_z);
  const StaticSummary st = line.solve_static(fair);
  EXPECT_TRUE(st.converged) << st.message;

  CatenaryProblem p{horizontal_span, c.depth + c.fairlead_z, c.length, wet_weight(c), c.ea, seabed};
  const CatenarySolution s = solve_catenary(p);
  EXPECT_TRUE(s.converged) << s.message;
  const LineOutputs out = line.outputs({fair, Vector3d::Zero()});
  Comparison cmp;
  // The line pulls the fairlead toward the anchor (-x) and down (-z).
  cmp.h_error = std::abs(-out.fairlead_force.x() - s.horizontal_tension) / s.horizontal_tension;
  cmp.v_error = std::abs(-out.fairlead_force.z() - s.fairlead_vertical) / s.fairlead_vertical;
  for (int i = 0; i <= segments; ++i) {
    const Eigen::Vector2d a = catenary_point(p, s, c.length * i / segments);
    const Vector3d expected(a.x(), 0.0, -c.depth + a.y());
    cmp.shape_error =
        std::max(cmp.shape_error, (out.node_positions[i] - expected).norm() / c.length);
  }
  return cmp;
}

// Tolerances of the lumped-mass line against the continuous catenary. Lumping the weight on
// the nodes and replacing the curve by chords is a second-order discretisation: the error
// falls as (L/N)^2 (measured: H 4.5e-3, 1.1e-3, 2.8e-4 at N = 10, 20, 40 for the hanging
// line). The bounds sit at about 1.5 times the errors measured at N = 20; seabed contact adds
// the error of locating the touchdown point between two nodes.
constexpr double kHangingTensionRelN20 = 1.7e-3;     // H and V, N = 20
constexpr double kHangingShapeOfLengthN20 = 1.7e-4;  // node distance / L, N = 20
constexpr double kSeabedTensionRelN20 = 2.6e-3;
constexpr double kSeabedShapeOfLengthN20 = 1.8e-4;
constexpr double kSeabedTensionRelN80 = 1e-4;  // convergence: N = 80
// Second order: doubling N divides the error by 4; 3 leaves room for round-off.
constexpr double kSecondOrderRatio = 3.0;

TEST(LumpedLineAtRest, MatchesTheFreelyHangingElasticCatenary) {
  // No seabed: the scaled OC4 line hangs below its anchor's level between its end points.
  const Comparison c20 = compare(20, false, 15.935);
  EXPECT_LT(c20.h_error, kHangingTensionRelN20);
  EXPECT_LT(c20.v_error, kHangingTensionRelN20);
  EXPECT_LT(c20.shape_error, kHangingShapeOfLengthN20);
  const Comparison c40 = compare(40, false, 15.935);
  EXPECT_GT(c20.h_error / c40.h_error, kSecondOrderRatio);
  EXPECT_GT(c20.v_error / c40.v_error, kSecondOrderRatio);
  EXPECT_GT(c20.shape_error / c40.shape_error, kSecondOrderRatio);
}

TEST(LumpedLineAtRest, MatchesTheCatenaryWithSeabedContact) {
  // The scaled OC4 line in its own 4 m depth: a third of it rests on the bed.
  const Comparison c20 = compare(20, true, 15.935);
  EXPECT_LT(c20.h_error, kSeabedTensionRelN20);
  EXPECT_LT(c20.v_error, kSeabedTensionRelN20);
  EXPECT_LT(c20.shape_error, kSeabedShapeOfLengthN20);
  const Comparison c80 = compare(80, true, 15.935);
  EXPECT_LT(c80.h_error, kSeabedTensionRelN80);
  EXPECT_LT(c80.v_error, kSeabedTensionRelN80);
}

TEST(LumpedLineAtRest, TautCatenaryOffTheBed) {
  // Pulled out to a span where the line lifts off its anchor (V > w L): the same form.
  const Oc4Line c;
  CatenaryProblem p{16.45, c.depth + c.fairlead_z, c.length, wet_weight(c), c.ea, true};
  const CatenarySolution s = solve_catenary(p);
  ASSERT_TRUE(s.converged) << s.message;
  ASSERT_GT(s.anchor_vertical, 0.0) << "the case must be off the bed";
  const Comparison c20 = compare(20, true, 16.45);
  EXPECT_LT(c20.h_error, kHangingTensionRelN20);
  EXPECT_LT(c20.v_error, kHangingTensionRelN20);
  EXPECT_LT(c20.shape_error, kHangingShapeOfLengthN20);
}

TEST(LumpedLineAtRest, StiffRopeAtLowTension) {
  // The basin's 2 mm Dyneema (EA = 3e5 N) hanging slack under 0.2 N: its stretch, 1e-7 m
  // per segment, is far below the distance between the catenary starting shape and the
  // discrete equilibrium, so the static solve must bring every segment out of slack first.
  LineParams lp;
  lp.anchor = Vector3d(0.0, 0.0, -3.0);
  lp.length = 3.5;
  lp.seabed.depth = 3.0;
  Line line(lp);
  const Vector3d fair(2.3, 0.0, -0.4);
  const StaticSummary st = line.solve_static(fair);
  ASSERT_TRUE(st.converged) << st.message;
  CatenaryProblem p{2.3, 2.6, 3.5, line.wet_weight_per_length(), 3e5, true};
  const CatenarySolution s = solve_catenary(p);
  ASSERT_TRUE(s.converged) << s.message;
  ASSERT_LT(s.fairlead_tension(), 0.25);
  const LineOutputs out = line.outputs({fair, Vector3d::Zero()});
  EXPECT_CLOSE(-out.fairlead_force.x(), s.horizontal_tension, kHangingTensionRelN20, 0.0);
  EXPECT_CLOSE(-out.fairlead_force.z(), s.fairlead_vertical, kHangingTensionRelN20, 0.0);
}

}  // namespace
}  // namespace basintwin::mooring
