// Wall time of driven runs (engine/sim/driver_run.hpp, docs/drivers.md) of tetrasub-1to40,
// 60 s at 200 Hz output: 0 = held fixed in F14 (long-crested), 1 = forced heave (2 cm, 1.6 s)
// in F14, 2 = mooring-only surge (5 cm, 20 s) in still water; and the static offset test of
// its mooring (7 offsets per DoF and the 6x6 matrix). The wave kinematics of a driven run are
// sampled exactly at every output time (no time interpolation), split out as in floater_bench.
#include <benchmark/benchmark.h>

#include "engine/cases/catalog.hpp"
#include "engine/floaters/catalog.hpp"
#include "engine/sim/driver_run.hpp"
#include "engine/sim/mooring_stiffness.hpp"

namespace {

namespace bc = basintwin::cases;
namespace bs = basintwin::sim;

bc::CaseSpec bench_case(int which) {
  bc::CaseSpec spec = *bc::Catalog::builtin().find_case("F14");
  spec.duration = 60.0;
  if (which == 0) spec.driver.mode = bc::DriverMode::kFixed;
  if (which == 1) {
    spec.driver.mode = bc::DriverMode::kPrescribed;
    spec.driver.motion = {bc::MotionType::kSinusoid, 2, 0.02, 1.6, 0.0, 3.0, {}, {}};
  }
  if (which == 2) {
    spec.wave.type = bc::WaveType::kStill;
    spec.driver.mode = bc::DriverMode::kMooringOnly;
    spec.driver.motion = {bc::MotionType::kSinusoid, 0, 0.05, 20.0, 0.0, 5.0, {}, {}};
  }
  return spec;
}

void BM_DrivenRun(benchmark::State& state) {
  const bc::CaseSpec spec = bench_case(static_cast<int>(state.range(0)));
  const auto& floater = *basintwin::floaters::find_builtin_floater("tetrasub-1to40");
  bs::RunTimings sum;
  for (auto _ : state) {
    bs::DriverRunInfo info;
    auto out = bs::run_driven(spec, floater, {}, {}, &info);
    benchmark::DoNotOptimize(out);
    sum.setup += info.timings.setup;
    sum.waves += info.timings.waves;
    sum.hydro += info.timings.hydro;
    sum.mooring += info.timings.mooring;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["setup_s"] = sum.setup / n;
  state.counters["waves_s"] = sum.waves / n;
  state.counters["hydro_s"] = sum.hydro / n;
  state.counters["mooring_s"] = sum.mooring / n;
  const char* labels[3] = {"fixed in F14", "forced heave in F14", "mooring-only surge"};
  state.SetLabel(labels[state.range(0)]);
}
BENCHMARK(BM_DrivenRun)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);

void BM_MooringStiffness(benchmark::State& state) {
  const bc::CaseSpec spec = *bc::Catalog::builtin().find_case("F11");
  const auto& floater = *basintwin::floaters::find_builtin_floater("tetrasub-1to40");
  for (auto _ : state) {
    auto k = bs::mooring_stiffness(spec, floater);
    benchmark::DoNotOptimize(k);
  }
}
BENCHMARK(BM_MooringStiffness)->Unit(benchmark::kMillisecond);

}  // namespace
