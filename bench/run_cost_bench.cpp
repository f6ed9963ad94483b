// The admission estimate's CPU time (engine/sim/run_cost.hpp) against the runs themselves: for
// each case the estimate, the CPU time of `run_case` (one iteration, the benchmark's CPU time)
// and the quantities the estimate's terms are made of, so that its coefficients can be fitted
// to measured runs (docs/server.md, "Admission", gives the fit). Cases: 0 = F11, 1 = F14,
// 2 = F14s (coupled, tetrasub-1to40, 60 s at 200 Hz), 3 = F14s wave-only (10 gauges), 4 = F11
// at 2000 Hz, 5 = F11 at 600 s (1187 frequencies; about a minute).
#include <benchmark/benchmark.h>

#include <string>

#include "engine/cases/catalog.hpp"
#include "engine/sim/floater_run.hpp"
#include "engine/sim/run_cost.hpp"

namespace {

namespace bc = basintwin::cases;
namespace bs = basintwin::sim;

bc::CaseSpec bench_case(int which) {
  const char* name = which == 1 ? "F14" : (which == 2 || which == 3 ? "F14s" : "F11");
  nlohmann::json doc = *bc::Catalog::builtin().find_case_document(name);
  const double duration = which == 5 ? 600.0 : 60.0;
  doc["duration"] = duration;
  if (doc["wave"].contains("focus_time")) doc["wave"]["focus_time"] = 0.5 * duration;
  if (which == 3) doc.erase("floater");
  if (which == 4) doc["output_rate_hz"] = 2000.0;
  auto parsed = bc::Catalog::builtin().parse(doc.dump());
  if (!parsed.ok()) throw std::runtime_error(parsed.message());
  return *parsed.value;
}

void BM_RunCost(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  const bc::CaseSpec spec = bench_case(which);
  const bs::RunCost cost = bs::estimate_cost(spec);
  for (auto _ : state) {
    auto out = bs::run_case(spec);
    benchmark::DoNotOptimize(out);
  }
  const double gauges = static_cast<double>(spec.gauges.size());
  const double strips = static_cast<double>(cost.anchors) - (cost.anchors > 0 ? gauges : 0.0);
  const double nodes = spec.duration / bs::CoupledOptions{}.kinematics_interval;
  const double n = static_cast<double>(cost.components);
  state.counters["estimated_s"] = cost.seconds;
  // The estimate's quantities: anchor pair products, (node, strip, bin) and (node, strip,
  // component) evaluations, (sample, gauge, bin) series terms, body steps.
  state.counters["anchor_pairs"] =
      cost.pair_entries > 0 ? static_cast<double>(cost.anchors) * 0.5 * n * n : 0.0;
  state.counters["kin_bins"] = nodes * strips * static_cast<double>(cost.bins);
  state.counters["kin_components"] = nodes * strips * n;
  state.counters["series_bins"] =
      static_cast<double>(cost.samples_per_channel) * gauges * static_cast<double>(cost.bins);
  state.counters["steps"] = static_cast<double>(cost.steps);
  const char* labels[] = {"F11", "F14", "F14s", "F14s wave only", "F11 2000 Hz", "F11 600 s"};
  state.SetLabel(labels[which]);
}
BENCHMARK(BM_RunCost)->DenseRange(0, 5)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(1);

// The estimate alone for the runs docs/server.md ("Admission") quotes: 0 = F11 at 3600 s,
// 1 = F14 at 2000 s and 2000 Hz, 2 = F14s at 500 s (the estimate's CPU time and memory).
void BM_Estimate(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  nlohmann::json doc = *bc::Catalog::builtin().find_case_document(which == 2 ? "F14s" : "F14");
  if (which == 0) doc = *bc::Catalog::builtin().find_case_document("F11");
  const double duration = which == 0 ? 3600.0 : (which == 1 ? 2000.0 : 500.0);
  doc["duration"] = duration;
  if (doc["wave"].contains("focus_time")) doc["wave"]["focus_time"] = 0.5 * duration;
  if (which == 1) doc["output_rate_hz"] = 2000.0;
  auto parsed = bc::Catalog::builtin().parse(doc.dump());
  if (!parsed.ok()) throw std::runtime_error(parsed.message());
  bs::RunCost cost;
  for (auto _ : state) cost = bs::estimate_cost(*parsed.value);
  state.counters["estimated_s"] = cost.seconds;
  state.counters["estimated_bytes"] = cost.bytes;
  const char* labels[] = {"F11 3600 s", "F14 2000 s 2000 Hz", "F14s 500 s"};
  state.SetLabel(labels[which]);
}
BENCHMARK(BM_Estimate)->DenseRange(0, 2)->Iterations(1);

}  // namespace
