// A grid of slack-snap runs (issue 18; label soak, about 10 s): a 3.5 m 2 mm Dyneema line,
// anchor on the bed 3 m down, its fairlead 0.4 m below the water line moved by
// 0.08 m (no spring; kN snaps of the rope itself) or 0.2 m (555.6 N/m series spring of
// 0.18 m) in surge at T = 2 s, for 6 s, over internal damping ratios 0 .. 3, 5 .. 40 segments
// and line steps of 0.5 .. 10 ms (280 runs). Every run must complete (the step may fall
// back to sub-steps, its last resort) and no segment may push. Source: the tension-only law
// T = max(0, EA strain + BA (dl/dt) / l0) is continuous and the vetted Newton step with its
// line search on a convex energy always finds a descent (docs/mooring.md); before issue 18,
// 217 of these runs stopped with "did not converge, even in 64 sub-steps". The counts of
// iterations and sub-steps are printed for docs/mooring.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>

#include "engine/mooring/line.hpp"

namespace bm = basintwin::mooring;
using Eigen::Vector3d;

namespace {

TEST(SlackStress, EverySlackSnapRunCompletes) {
  int runs = 0, split_runs = 0, worst_split = 1;
  long iterations = 0, steps = 0;
  for (const bool spring : {false, true}) {
    for (const double zeta : {0.0, 0.1, 0.5, 0.8, 1.0, 1.5, 3.0}) {
      for (const int segments : {5, 10, 20, 40}) {
        for (const double dt : {0.01, 0.005, 0.0025, 0.00125, 0.0005}) {
          bm::LineParams p;
          p.anchor = Vector3d(0.0, 0.0, -3.0);
          p.length = 3.5;
          p.seabed.depth = 3.0;
          p.segments = segments;
          p.internal_damping_ratio = zeta;
          Vector3d mean(2.3, 0.0, -0.4);  // chord 3.47 m: slack without a spring
          double amplitude = 0.08;        // [m]
          if (spring) {
            p.spring_stiffness = 555.6;
            p.spring_length = 0.18;
            mean = Vector3d(2.7, 0.0, -0.4);  // taut at rest, slack at -0.2 m
            amplitude = 0.2;
          }
          bm::Line line(p);
          ASSERT_TRUE(line.solve_static(mean).converged);
          const double omega = std::numbers::pi;
          int max_split = 1;
          double seg_min = 1e300;
          for (int k = 1; k <= static_cast<int>(std::lround(6.0 / dt)); ++k) {
            const double t = k * dt;
            bm::LineInputs in;
            in.fairlead_position = mean + std::sin(omega * t) * Vector3d(amplitude, 0.0, 0.03);
            in.fairlead_velocity = omega * std::cos(omega * t) * Vector3d(amplitude, 0.0, 0.03);
            ASSERT_NO_THROW(line.step(in, dt))
                << "spring " << spring << " zeta " << zeta << " segments " << segments << " dt "
                << dt << " t " << t;
            iterations += line.last_newton_iterations();
            ++steps;
            max_split = std::max(max_split, line.last_substeps());
            for (const double s : line.segment_tensions()) seg_min = std::min(seg_min, s);
          }
          EXPECT_GE(seg_min, 0.0);
          ++runs;
          if (max_split > 1) ++split_runs;
          worst_split = std::max(worst_split, max_split);
        }
      }
    }
  }
  std::cout << "measured: " << runs << " runs complete, " << static_cast<double>(iterations) / steps
            << " Newton iterations per step, " << split_runs
            << " runs split some step, at most into " << worst_split << " sub-steps\n";
  EXPECT_EQ(runs, 280);
}

}  // namespace
