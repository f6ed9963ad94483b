// Cost of the implicit line step when lines go slack and snap taut (issue 18): the four-line
// 2 mm Dyneema mooring of tests/mooring/data/dyneema-four-line.json (EA 3.1e5 N, 0.00625 kg/m,
// 20 segments, 555.6 N/m series springs of 0.18 m; front pair of 4.2 m sharing one fairlead,
// back pair of 3.3 m), its fairleads driven in surge by x(t) = A (0.05 sin(2 pi t / 2) +
// 0.03 sin(2 pi t / 12)) m at 5 ms steps, as the `mooring_only` driver does. A = 1 is the
// issue's case (the front lines go slack and snap taut every 2 s); A = 0.1 keeps every line
// taut, the baseline a robust step must not slow down. Arguments: the damping ratio zeta
// times 100, and A times 10. Counters: CPU seconds per simulated second, Newton iterations
// per line step, and the share of steps that needed sub-steps.
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>

#include "engine/mooring/mooring.hpp"

namespace {

using basintwin::mooring::AttachedLine;
using basintwin::mooring::BodyPose;
using basintwin::mooring::BodyVelocity;
using basintwin::mooring::LineParams;
using basintwin::mooring::Mooring;
using Eigen::Vector3d;

// The fixture's layout in the basin frame, the body at the DHI basin's floater position
// (7.73, 15) m, the bed 3 m down.
Mooring issue_mooring(double zeta) {
  const Vector3d body(7.73, 15.0, 0.0);
  auto line = [&](double length, double ax, double ay) {
    LineParams p;
    p.anchor = body + Vector3d(ax, ay, -3.0);
    p.length = length;
    p.diameter = 0.002;
    p.mass_per_length = 0.00625;
    p.axial_stiffness = 3.1e5;
    p.internal_damping_ratio = zeta;
    p.spring_stiffness = 555.6;
    p.spring_length = 0.18;
    p.segments = 20;
    p.seabed.depth = 3.0;
    return p;
  };
  std::vector<AttachedLine> lines = {
      {"ML1", line(4.2, -4.4, 1.9), {-1.5, 0.0, -0.3}},
      {"ML2", line(4.2, -4.4, -1.9), {-1.5, 0.0, -0.3}},
      {"ML3", line(3.3, 2.2, 3.1), {0.75, 1.3, -0.3}},
      {"ML4", line(3.3, 2.2, -3.1), {0.75, -1.3, -0.3}},
  };
  return Mooring(std::move(lines));
}

void surge(double t, double scale, BodyPose& pose, BodyVelocity& vel) {
  const double w1 = 2.0 * std::numbers::pi / 2.0, w2 = 2.0 * std::numbers::pi / 12.0;
  pose.position =
      Vector3d(7.73 + scale * (0.05 * std::sin(w1 * t) + 0.03 * std::sin(w2 * t)), 15.0, 0.0);
  vel.linear =
      Vector3d(scale * (0.05 * w1 * std::cos(w1 * t) + 0.03 * w2 * std::cos(w2 * t)), 0.0, 0.0);
}

void BM_SlackSnap(benchmark::State& state) {
  const double zeta = state.range(0) / 100.0;
  const double scale = state.range(1) / 10.0;
  constexpr double kDuration = 60.0;  // [s] simulated
  constexpr double kDt = 0.005;       // [s] the drivers' line step
  const int steps = static_cast<int>(std::lround(kDuration / kDt));
  long newton = 0, line_steps = 0, split = 0;
  for (auto _ : state) {
    Mooring m = issue_mooring(zeta);
    BodyPose pose;
    BodyVelocity vel;
    surge(0.0, scale, pose, vel);
    if (!m.solve_static(pose).converged) state.SkipWithError("static solve failed");
    for (int k = 1; k <= steps; ++k) {
      surge(k * kDt, scale, pose, vel);
      benchmark::DoNotOptimize(m.step(pose, vel, kDt));
      for (std::size_t i = 0; i < m.size(); ++i) {
        newton += m.line(i).last_newton_iterations();
        split += m.line(i).last_substeps() > 1 ? 1 : 0;
        ++line_steps;
      }
    }
  }
  state.counters["newton_per_step"] = static_cast<double>(newton) / line_steps;
  state.counters["split_steps_pct"] = 100.0 * static_cast<double>(split) / line_steps;
  state.counters["cpu_s_per_sim_s"] = benchmark::Counter(
      kDuration, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// Taut baseline (A = 0.1) at zeta 0 and 0.8, then the issue's case at 0, 0.5, 0.8, 1.5.
BENCHMARK(BM_SlackSnap)
    ->Args({0, 1})
    ->Args({80, 1})
    ->Args({0, 10})
    ->Args({50, 10})
    ->Args({80, 10})
    ->Args({150, 10})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime();

}  // namespace
