// Wall time of the mooring for 60 s of simulated time: four 20-segment 2 mm Dyneema lines
// (EA = 3e5 N) with series springs, in the tetrasub-like layout of the basin (front lines
// ML1/ML2 of 4.5 m sharing the front fairlead, back lines ML3/ML4 of 3.5 m), the body
// following a prescribed surge/heave/pitch motion at the wave period. The argument is the
// body step in microseconds. For comparison (bench/RESULTS.md): MoorDyn 2.7.1 with
// explicit RK2 needs a 2e-5 s step on such lines and takes 48 s for this.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "engine/mooring/mooring.hpp"

namespace {

using basintwin::mooring::AttachedLine;
using basintwin::mooring::BodyPose;
using basintwin::mooring::BodyVelocity;
using basintwin::mooring::LineIntegrator;
using basintwin::mooring::LineParams;
using basintwin::mooring::LineSolverOptions;
using basintwin::mooring::Mooring;
using Eigen::Vector3d;

// A plausible layout, not the calibrated floater (engine/cases owns that): anchors on the
// bed (h = 3 m), fairleads 0.4 m below the water line, straight-line lengths chosen for
// about 30 N of pretension with 100 N/m springs of 0.3 m.
Mooring basin_like_mooring(LineIntegrator scheme) {
  auto line = [](double length, const Vector3d& anchor) {
    LineParams p;
    p.anchor = anchor;
    p.length = length;
    p.diameter = 0.002;
    p.mass_per_length = 0.00625;
    p.axial_stiffness = 3e5;
    p.spring_stiffness = 100.0;
    p.spring_length = 0.3;
    p.segments = 20;
    p.seabed.depth = 3.0;
    return p;
  };
  const Vector3d front(-1.2, 0.0, -0.4);
  const Vector3d back_left(0.6, 1.04, -0.4);
  const Vector3d back_right(0.6, -1.04, -0.4);
  const double deg = std::numbers::pi / 180.0;
  // Horizontal reach of a straight line of total length D = L (1 + T/EA) + L_s + T/k_s
  // dropping 2.6 m, T = 30 N.
  auto reach = [](double length) {
    const double d = length * (1.0 + 30.0 / 3e5) + 0.3 + 0.3;
    return std::sqrt(d * d - 2.6 * 2.6);
  };
  auto anchor_from = [&](const Vector3d& fair, double length, double heading_deg) {
    const double r = reach(length);
    return Vector3d(fair.x() + r * std::cos(heading_deg * deg),
                    fair.y() + r * std::sin(heading_deg * deg), -3.0);
  };
  std::vector<AttachedLine> lines = {
      {"ML1", line(4.5, anchor_from(front, 4.5, 150.0)), front},
      {"ML2", line(4.5, anchor_from(front, 4.5, 210.0)), front},
      {"ML3", line(3.5, anchor_from(back_left, 3.5, 60.0)), back_left},
      {"ML4", line(3.5, anchor_from(back_right, 3.5, -60.0)), back_right},
  };
  LineSolverOptions opt;
  opt.integrator = scheme;
  return Mooring(std::move(lines), {}, opt);
}

// Body motion: surge 5 cm, heave 2 cm, pitch 2 deg at T = 2 s.
void body_motion(double t, BodyPose& pose, BodyVelocity& vel) {
  const double omega = std::numbers::pi;
  const double s = std::sin(omega * t), c = std::cos(omega * t);
  const double pitch_amp = 2.0 * std::numbers::pi / 180.0;
  pose.position = Vector3d(0.05 * s, 0.0, 0.02 * s);
  pose.rotation = Eigen::AngleAxisd(pitch_amp * s, Vector3d::UnitY()).toRotationMatrix();
  vel.linear = omega * c * Vector3d(0.05, 0.0, 0.02);
  vel.angular = Vector3d(0.0, omega * c * pitch_amp, 0.0);
}

void run(benchmark::State& state, LineIntegrator scheme) {
  const double dt = static_cast<double>(state.range(0)) * 1e-6;
  const int steps = static_cast<int>(std::lround(60.0 / dt));
  double checksum = 0.0;
  double newton = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    Mooring mooring = basin_like_mooring(scheme);
    BodyPose pose;
    BodyVelocity vel;
    body_motion(0.0, pose, vel);
    if (!mooring.solve_static(pose).converged) state.SkipWithError("static solve failed");
    state.ResumeTiming();
    for (int i = 1; i <= steps; ++i) {
      body_motion(i * dt, pose, vel);
      checksum += mooring.step(pose, vel, dt).tensions[2];
      for (std::size_t k = 0; k < mooring.size(); ++k) {
        newton += mooring.line(k).last_newton_iterations();
      }
    }
  }
  benchmark::DoNotOptimize(checksum);
  state.counters["line_steps"] = 4.0 * steps;
  state.counters["newton_per_step"] =
      newton / (4.0 * steps * static_cast<double>(state.iterations()));
}

void BM_Mooring60sBdf2(benchmark::State& state) { run(state, LineIntegrator::kBdf2); }
void BM_Mooring60sBackwardEuler(benchmark::State& state) {
  run(state, LineIntegrator::kBackwardEuler);
}

}  // namespace

// Body steps 2.5 ms, 5 ms (200 Hz, the output rate) and 10 ms.
BENCHMARK(BM_Mooring60sBdf2)->Arg(2500)->Arg(5000)->Arg(10000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Mooring60sBackwardEuler)->Arg(5000)->Unit(benchmark::kMillisecond);
