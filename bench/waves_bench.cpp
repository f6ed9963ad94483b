// Cost of the wave model for the paper's runs (second order on, flap generation, 200 Hz):
//  - the one-off set-up: WaveField construction (pair kernel table, spurious free waves) and the
//    per-point precomputation of the second-order bins (10 gauges, or 100 kinematics points);
//  - the time per simulated second after that: 10 gauge series (WG1-WG11 less WG5), or 200
//    steps of full kinematics (elevation, velocity, acceleration, pressure) at 100 points.
// F11: unidirectional, 161 frequencies (0.25-1.5 Hz, df = 1/128 Hz). F14s: sigma_theta = 20 deg,
// 161 frequencies x 15 directions.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "engine/waves/focused_group.hpp"
#include "engine/waves/wave_field.hpp"

namespace bw = basintwin::waves;

namespace {

constexpr double kRate = 200.0;  // output rate [Hz]

struct Gauge {
  double x, y;
};
// Table 1 of the paper (WG5 has no position).
const std::vector<Gauge> kGauges{{5.58, 14.94}, {7.83, 13.56}, {7.83, 16.32}, {6.98, 12.8},
                                 {2.74, 15.01}, {2.24, 15.01}, {1.74, 14.99}, {6.98, 18.8},
                                 {6.9, 10.45},  {11.93, 15.04}};

bw::FocusedGroupParams params(bool f14_spread) {
  bw::FocusedGroupParams p;
  p.hs = f14_spread ? 0.218 : 0.165;
  p.tp = f14_spread ? 2.245 : 2.024;
  p.focus_amplitude = f14_spread ? 0.245 : 0.196;
  p.focus_x = 7.73;
  p.focus_y = 15.0;
  p.focus_time = 30.0;
  p.spreading_deg = f14_spread ? 20.0 : 0.0;
  p.n_directions = f14_spread ? 15 : 1;
  p.f_min_hz = 0.25;
  p.f_max_hz = 1.5;
  p.n_frequencies = 161;
  return p;
}

std::vector<Eigen::Vector3d> kinematics_points() {
  // 100 points over the floater's footprint (3 m x 3 m around the tower, 0.1 to 1.0 m deep).
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 100; ++i) {
    pts.emplace_back(6.2 + 0.3 * (i % 10), 13.5 + 0.3 * ((i / 10) % 10), -0.1 - 0.09 * (i % 11));
  }
  return pts;
}

const bw::WaveField& field(bool f14_spread) {
  static std::unique_ptr<bw::WaveField> fields[2];
  auto& f = fields[f14_spread ? 1 : 0];
  if (!f) {
    f = std::make_unique<bw::WaveField>(
        bw::focused_group_components(params(f14_spread), bw::Basin{}), bw::Basin{});
  }
  return *f;
}

void BM_Construct(benchmark::State& state) {
  const bool spread = state.range(0) != 0;
  const auto comps = bw::focused_group_components(params(spread), bw::Basin{});
  for (auto _ : state) {
    bw::WaveField w(comps, bw::Basin{});
    benchmark::DoNotOptimize(w.free_waves().size());
  }
  state.counters["components"] = static_cast<double>(comps.size());
  state.counters["free_waves"] = static_cast<double>(field(spread).free_waves().size());
}
BENCHMARK(BM_Construct)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(2);

// Precomputation for the 10 gauges (one sample each).
void BM_GaugePrecompute(benchmark::State& state) {
  const auto& w = field(state.range(0) != 0);
  for (auto _ : state) {
    for (const auto& g : kGauges)
      benchmark::DoNotOptimize(w.elevation_series(g.x, g.y, 0.0, 1.0 / kRate, 1));
  }
}
BENCHMARK(BM_GaugePrecompute)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(2);

// 10 gauges, 60 simulated seconds at 200 Hz (includes the precomputation: subtract it).
void BM_GaugeSeries60s(benchmark::State& state) {
  const auto& w = field(state.range(0) != 0);
  for (auto _ : state) {
    for (const auto& g : kGauges) {
      benchmark::DoNotOptimize(w.elevation_series(g.x, g.y, 0.0, 1.0 / kRate, 60 * 200));
    }
  }
}
BENCHMARK(BM_GaugeSeries60s)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_PreparePoints(benchmark::State& state) {
  const bool spread = state.range(0) != 0;
  const auto comps = bw::focused_group_components(params(spread), bw::Basin{});
  bw::WaveField w(comps, bw::Basin{});
  const auto pts = kinematics_points();
  for (auto _ : state) w.prepare_points(pts);
}
BENCHMARK(BM_PreparePoints)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1);

// One simulated second: 200 steps x 100 points of full kinematics from anchors.
void BM_KinematicsSecond(benchmark::State& state) {
  const bool spread = state.range(0) != 0;
  static std::unique_ptr<bw::WaveField> prepared[2];
  auto& w = prepared[spread ? 1 : 0];
  const auto pts = kinematics_points();
  if (!w) {
    w = std::make_unique<bw::WaveField>(bw::focused_group_components(params(spread), bw::Basin{}),
                                        bw::Basin{});
    w->prepare_points(pts);
  }
  double t = 29.0;
  for (auto _ : state) {
    for (int step = 0; step < 200; ++step) {
      t += 1.0 / kRate;
      for (const auto& p : pts) {
        // A point displaced by a few centimetres still uses its anchor.
        benchmark::DoNotOptimize(w->sample(p + Eigen::Vector3d(0.02, 0.0, 0.01), t));
      }
    }
  }
}
BENCHMARK(BM_KinematicsSecond)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
