// Wall time per simulated second of a coupled floater run (engine/sim/floater_run.hpp):
// tetrasub-1to40 with its four dynamic lines (10 segments each, series springs), split into
// the wave kinematics (strip sampling and the gauge series), the Morison loads, the mooring
// (line loads at the RK4 stages and the implicit line steps) and the body (RK4 algebra and
// the (M + A) solves). The argument selects the case: 0 = F14s (spread, the issue's
// benchmark), 1 = F14 (long-crested), 2 = a pitch decay in still water. 60 s of each are
// simulated (the wave field's setup is reported apart, it does not scale with duration).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <utility>

#include "engine/cases/catalog.hpp"
#include "engine/floaters/catalog.hpp"
#include "engine/sim/floater_run.hpp"
#include "engine/sim/wave_run.hpp"

namespace {

namespace bc = basintwin::cases;
namespace bs = basintwin::sim;

bc::CaseSpec bench_case(int which) {
  bc::CaseSpec spec;
  if (which == 2) {
    spec = *bc::Catalog::builtin().find_case("F14");
    spec.wave.type = bc::WaveType::kStill;
    spec.initial_offset.pitch_deg = 2.0;
  } else {
    spec = *bc::Catalog::builtin().find_case(which == 0 ? "F14s" : "F14");
  }
  spec.floater = "tetrasub-1to40";
  spec.duration = 60.0;
  return spec;
}

// Runs the case once per iteration and reports the engine's own timings: the setup per run,
// the rest per simulated second.
void run_and_count(benchmark::State& state, const bc::CaseSpec& spec,
                   const basintwin::floaters::FloaterSpec& floater) {
  bs::RunTimings sum;
  for (auto _ : state) {
    bs::FloaterRunInfo info;
    auto out = bs::run_floater(spec, floater, {}, {}, &info);
    benchmark::DoNotOptimize(out);
    sum.setup += info.timings.setup;
    sum.waves += info.timings.waves;
    sum.hydro += info.timings.hydro;
    sum.mooring += info.timings.mooring;
    sum.body += info.timings.body;
  }
  const double per = 1.0 / (static_cast<double>(state.iterations()) * spec.duration);
  state.counters["setup_s"] = sum.setup / static_cast<double>(state.iterations());
  state.counters["waves_s_per_sim_s"] = sum.waves * per;
  state.counters["hydro_s_per_sim_s"] = sum.hydro * per;
  state.counters["mooring_s_per_sim_s"] = sum.mooring * per;
  state.counters["body_s_per_sim_s"] = sum.body * per;
}

void BM_FloaterRun(benchmark::State& state) {
  const bc::CaseSpec spec = bench_case(static_cast<int>(state.range(0)));
  run_and_count(state, spec, *basintwin::floaters::find_builtin_floater("tetrasub-1to40"));
  state.SetLabel(state.range(0) == 0 ? "F14s" : (state.range(0) == 1 ? "F14" : "pitch decay"));
}
BENCHMARK(BM_FloaterRun)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->Repetitions(1);

// Issue 20's third target: the wave-only F14s run (no floater), 60 s at 200 Hz with the
// basin's gauges (the ten of Table 1 with a position) and the paddle stroke, setup included.
void BM_WaveOnlyRun(benchmark::State& state) {
  bc::CaseSpec spec = *bc::Catalog::builtin().find_case(state.range(0) == 0 ? "F14s" : "F14");
  spec.floater.reset();
  spec.duration = 60.0;
  std::size_t gauges = 0;
  for (auto _ : state) {
    auto out = bs::run_wave_only(spec);
    gauges = out.channels.size() - 1;  // less the paddle stroke
    benchmark::DoNotOptimize(out);
  }
  state.counters["gauges"] = static_cast<double>(gauges);
  state.SetLabel(state.range(0) == 0 ? "F14s wave only" : "F14 wave only");
}
BENCHMARK(BM_WaveOnlyRun)->Arg(0)->Arg(1)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(1);

// Is the 25 ms kinematics grid what the accuracy needs? 60 s of F14s (or F14) coupled with the
// kinematics sampled every `interval` ms and interpolated by the cubic, against a 5 ms grid
// (one sample per body step, no interpolation between steps): the largest difference over
// the run of surge, heave, pitch, Fx, Fz, My and the ML1 tension, each as a fraction of that
// channel's largest magnitude (the worst of them in the counter worst_rel, each in its own
// counter), and the CPU time of the run. Arguments: case (0 = F14s, 1 = F14), interval [ms],
// and a strip divisor s (every member's strip length divided by s, for run and reference:
// s = 1 is the floater as built; 2 halves the strips, so that a strip crossing the surface is
// half as long).
void BM_KinematicsInterval(benchmark::State& state) {
  const bc::CaseSpec spec = bench_case(static_cast<int>(state.range(0)));
  auto floater = *basintwin::floaters::find_builtin_floater("tetrasub-1to40");
  const auto divisor = state.range(2);
  for (auto& m : floater.members) m.strip_length /= static_cast<double>(divisor);
  static std::map<std::pair<int, int>, bs::RunOutput> references;
  auto& ref = references[{static_cast<int>(state.range(0)), static_cast<int>(divisor)}];
  if (ref.channels.empty()) {
    bs::CoupledOptions fine;
    fine.kinematics_interval = 0.005;
    ref = bs::run_floater(spec, floater, {}, fine);
  }
  bs::CoupledOptions options;
  options.kinematics_interval = 1e-3 * static_cast<double>(state.range(1));
  bs::RunOutput out;
  for (auto _ : state) out = bs::run_floater(spec, floater, {}, options);
  double worst = 0.0;
  for (const char* name :
       {"surge", "heave", "pitch", "force.Fx", "force.Fz", "force.My", "tension.ML1"}) {
    const auto* a = ref.find(name);
    const auto* b = out.find(name);
    double scale = 0.0, diff = 0.0;
    for (std::size_t i = 0; i < a->size(); ++i) {
      scale = std::max(scale, std::abs((*a)[i]));
      diff = std::max(diff, std::abs((*a)[i] - (*b)[i]));
    }
    const double rel = scale > 0.0 ? diff / scale : diff;
    state.counters[name] = rel;
    worst = std::max(worst, rel);
  }
  state.counters["worst_rel"] = worst;
  state.SetLabel(std::string(state.range(0) == 0 ? "F14s" : "F14") + ", kinematics every " +
                 std::to_string(state.range(1)) + " ms, strips / " + std::to_string(divisor));
}
BENCHMARK(BM_KinematicsInterval)
    ->ArgsProduct({{0, 1}, {10, 25, 50, 100}, {1}})
    ->ArgsProduct({{0, 1}, {10, 25, 50}, {2}})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->Repetitions(1);

// How the cost grows (issue 9): a 20 s run of F14s (spread at 20 deg, second order, flap
// generation) with one parameter changed from its catalogue value. Arguments: the
// parameter (0 = directions, 1 = frequency components, 2 = segments per line, 3 = output rate)
// and its value. Reported per simulated second, with the setup apart.
void BM_FloaterScaling(benchmark::State& state) {
  bc::CaseSpec spec = *bc::Catalog::builtin().find_case("F14s");
  spec.floater = "tetrasub-1to40";
  spec.duration = 20.0;
  auto floater = *basintwin::floaters::find_builtin_floater("tetrasub-1to40");
  const auto value = state.range(1);
  const char* label = "";
  switch (state.range(0)) {
    case 0:
      spec.wave.n_directions = static_cast<int>(value);
      label = "directions";
      break;
    case 1:
      spec.wave.n_frequencies = static_cast<int>(value);
      label = "frequencies";
      break;
    case 2:
      for (auto& line : floater.lines) line.line.segments = static_cast<int>(value);
      label = "segments per line";
      break;
    default:
      spec.output_rate_hz = static_cast<double>(value);
      label = "output rate [Hz]";
      break;
  }
  run_and_count(state, spec, floater);
  state.SetLabel(std::string(label) + " = " + std::to_string(value));
}
BENCHMARK(BM_FloaterScaling)
    ->ArgsProduct({{0}, {3, 7, 15, 31}})
    ->ArgsProduct({{1}, {40, 80, 160}})
    ->ArgsProduct({{2}, {5, 10, 20, 40}})
    ->ArgsProduct({{3}, {50, 200}})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->Repetitions(1);

}  // namespace
