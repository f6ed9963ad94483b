// The run-cost estimate (issue 22, item 2) against the runs themselves: its sample and
// channel counts are the ones the run writes (every driver mode, short runs), its wave-field
// sizes follow the schema's rules (docs/cases.md: n_frequencies x n_directions components,
// bins 2 f_max / df + 1), and a cancel reaches the wave field's setup: a run whose setup takes
// seconds stops within kCancelBound of the first poll that asks it to (target 1 s; the bound
// allows for a loaded 2-core machine).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "engine/cases/catalog.hpp"
#include "engine/sim/floater_run.hpp"
#include "engine/sim/run_cost.hpp"

namespace bc = basintwin::cases;
namespace bs = basintwin::sim;
using Clock = std::chrono::steady_clock;

namespace {

constexpr auto kCancelBound = std::chrono::seconds(2);

bc::CaseSpec parse(const std::string& text) {
  auto parsed = bc::Catalog::builtin().parse(text);
  EXPECT_TRUE(parsed.ok()) << parsed.message();
  return parsed.value.value_or(bc::CaseSpec{});
}

bc::CaseSpec catalogue(const std::string& name, double duration) {
  nlohmann::json doc = *bc::Catalog::builtin().find_case_document(name);
  doc["duration"] = duration;
  if (doc["wave"].contains("focus_time")) doc["wave"]["focus_time"] = 0.5 * duration;
  return parse(doc.dump());
}

void expect_counts_of_the_run(const bc::CaseSpec& spec) {
  const bs::RunCost cost = bs::estimate_cost(spec);
  const bs::RunOutput out = bs::run_case(spec);
  EXPECT_EQ(cost.channels, static_cast<std::int64_t>(out.channels.size())) << spec.name;
  EXPECT_EQ(cost.samples_per_channel, static_cast<std::int64_t>(out.samples())) << spec.name;
  EXPECT_EQ(cost.samples, cost.channels * cost.samples_per_channel);
  EXPECT_GT(cost.bytes, 8.0 * static_cast<double>(cost.samples)) << spec.name;
  EXPECT_GT(cost.seconds, 0.0) << spec.name;
}

TEST(RunCost, CountsAreTheRunsOwnInEveryDriverMode) {
  expect_counts_of_the_run(catalogue("F11", 2.0));  // coupled, the paper's floater
  nlohmann::json wave_only = *bc::Catalog::builtin().find_case_document("F11");
  wave_only.erase("floater");
  wave_only["duration"] = 2.0;
  wave_only["wave"]["focus_time"] = 1.0;
  expect_counts_of_the_run(parse(wave_only.dump()));
  expect_counts_of_the_run(parse(
      R"({"name": "fixed", "wave": {"type": "regular", "height": 0.05, "period": 2.0},
          "duration": 1.0, "floater": "tetrasub-1to40",
          "driver": {"mode": "fixed", "datum": "design"}})"));
  expect_counts_of_the_run(parse(
      R"({"name": "lines", "wave": {"type": "still"}, "duration": 1.0,
          "floater": "tetrasub-1to40",
          "driver": {"mode": "mooring_only", "node_positions": true,
                     "motion": {"type": "sinusoid", "dof": "surge", "amplitude": 0.01,
                                "period": 2.0}}})"));
}

TEST(RunCost, WaveFieldSizesFollowTheSchema) {
  const bs::RunCost f14s = bs::estimate_cost(catalogue("F14s", 60.0));
  const bc::CaseSpec spec = catalogue("F14s", 60.0);
  EXPECT_EQ(f14s.frequencies, spec.wave.n_frequencies);
  EXPECT_EQ(f14s.directions, 15);
  EXPECT_EQ(f14s.components, spec.wave.n_frequencies * 15);
  const double df = (spec.wave.f_max_hz - spec.wave.f_min_hz) / (spec.wave.n_frequencies - 1);
  EXPECT_EQ(f14s.bins, 2 * std::llround(spec.wave.f_max_hz / df) + 1);
  // Still water: no field.
  const bs::RunCost still =
      bs::estimate_cost(parse(R"({"name": "still", "wave": {"type": "still"}})"));
  EXPECT_EQ(still.components, 0);
  EXPECT_EQ(still.pair_entries, 0);
}

TEST(RunCost, ACancelReachesTheWaveFieldSetup) {
  // F14s at 120 s: 214 frequencies x 15 directions = 3210 components; the pair sums at the
  // floater's strips keep the setup busy for seconds, with progress at 0.
  const bc::CaseSpec spec = catalogue("F14s", 120.0);
  bs::RunControl control;
  const auto start = Clock::now();
  const auto ask_at = start + std::chrono::milliseconds(500);
  Clock::time_point first_yes{};
  double progress = 0.0;
  control.progress = [&](double f) { progress = f; };
  control.cancelled = [&] {
    const auto now = Clock::now();
    if (now < ask_at) return false;
    if (first_yes == Clock::time_point{}) first_yes = now;
    return true;
  };
  EXPECT_THROW(bs::run_case(spec, control), bs::RunCancelled);
  const auto stopped = Clock::now();
  ASSERT_NE(first_yes, Clock::time_point{}) << "the run ended before it was asked to stop";
  EXPECT_LT(stopped - ask_at, kCancelBound);
  EXPECT_EQ(progress, 0.0) << "the cancel came after the setup: the test needs a larger case";
  std::cout << "stopped "
            << std::chrono::duration_cast<std::chrono::milliseconds>(stopped - ask_at).count()
            << " ms after the cancel was asked\n";
}

TEST(RunCost, BytesAreFormattedWithDecimalUnits) {
  EXPECT_EQ(bs::format_bytes(1.5e9), "1.5 GB");
  EXPECT_EQ(bs::format_bytes(12e6), "12 MB");
  EXPECT_EQ(bs::format_bytes(800.0), "800 B");
}

}  // namespace
