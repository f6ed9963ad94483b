// The synthetic recovery fit of calibration_fit_test (four spar parameters from three 20 s
// decays at 10 Hz, server/calibration/test_floaters.hpp) end to end: the wall time of the
// whole fit with the engine runs on 1 and on 2 threads. One iteration each (a fit is seconds).
#include <benchmark/benchmark.h>

#include "server/calibration/calibrate.hpp"
#include "server/calibration/test_floaters.hpp"

namespace cal = basintwin::calibration;

static void BM_SyntheticRecoveryFit(benchmark::State& state) {
  const auto parsed = cal::parse_calibration_spec(
      cal::testing::recovery_spec(20.0, 10.0, 1e-4, 0.02, static_cast<int>(state.range(0))));
  if (!parsed.ok()) {
    state.SkipWithError(parsed.message().c_str());
    return;
  }
  for (auto _ : state) {
    const auto r = cal::calibrate(*parsed.value);
    state.counters["iterations"] = r.iterations;
    state.counters["engine_runs"] = static_cast<double>(r.engine_runs);
    state.counters["plate_cd_err_pct"] = 100.0 * (r.parameters[0].final / 5.0 - 1.0);
  }
}
BENCHMARK(BM_SyntheticRecoveryFit)
    ->Arg(1)
    ->Arg(2)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();
