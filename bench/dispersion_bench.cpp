// Cost of one dispersion solve (Newton on omega^2 = g k tanh(k h)) across the wave band of
// the paper's basin (h = 3 m) and in shallow water.
#include <benchmark/benchmark.h>

#include "engine/waves/dispersion.hpp"

static void BM_WaveNumberBasin(benchmark::State& state) {
  double omega = 1.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(basintwin::waves::wave_number(omega, 3.0));
    omega = omega < 12.0 ? omega + 0.01 : 1.0;
  }
}
BENCHMARK(BM_WaveNumberBasin);

static void BM_WaveNumberShallow(benchmark::State& state) {
  double omega = 0.01;
  for (auto _ : state) {
    benchmark::DoNotOptimize(basintwin::waves::wave_number(omega, 0.2));
    omega = omega < 1.0 ? omega + 0.001 : 0.01;
  }
}
BENCHMARK(BM_WaveNumberShallow);
