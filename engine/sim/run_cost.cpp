#include "engine/sim/run_cost.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>

#include "engine/hydro/morison.hpp"
#include "engine/sim/floater_run.hpp"
#include "engine/sim/wave_run.hpp"
#include "engine/waves/pair_table.hpp"

namespace basintwin::sim {
namespace {

// Coefficients of the estimate, measured on the reference machine (docs/server.md,
// "Admission": peak RSS by /usr/bin/time -v and CPU seconds of `simulate` runs, fitted).
// Bytes per output sample: the engine's channel, the server's copy of it and the stored
// blob being written.
constexpr double kBytesPerSample = 3.0 * sizeof(double);
// Bytes per second-order kernel entry: the kernel (80 B) and its per-entry depth factors.
constexpr double kBytesPerPairEntry = 150.0;
// And the pair sums' coefficient table of the SIMD kernels (14 doubles per entry), kept only
// while it takes at most 64 MiB (a larger one is written per frequency as points need it).
constexpr double kBytesPerCoefEntry = 112.0;
constexpr double kMaxCoefBytes = 64.0 * 1024 * 1024;
// Bytes per (anchor, bin): the elevation, potential and three velocity bins (complex).
constexpr double kBytesPerAnchorBin = 5.0 * 16.0;
// Bytes per linear component (the field's per-component arrays) and per component pair kept
// aside by the spurious free-wave merge (an upper bound: most pairs are merged on the fly).
constexpr double kBytesPerComponent = 200.0;
constexpr double kBytesPerComponentPair = 8.0;
// CPU seconds per pair product of the per-point pair sums (anchors and gauges), per component
// pair of the spurious free waves (flap and flap2 generation), per kinematics bin evaluation
// (second order, depth profiles, interpolation: per strip and 25 ms node), per kinematics
// component evaluation (the tracked first order), per output bin evaluation of a gauge
// series, and per body step (Morison loads, lines, the body). Refitted 2026-12-22 (session 3,
// after the floater's loops and the paddle integrals) to six measured runs
// (bench/run_cost_bench.cpp; docs/server.md, "Admission"): the first-order coefficient fixed
// from the profile of F14s, the others by least squares on the relative error. The free-wave
// coefficient refitted again (session 4, the pair waves in vector lanes: 9.93e-8 before) by
// least squares on the relative error of the two runs it matters to, F14s coupled and
// wave-only (the other terms kept).
constexpr double kSecondsPerPairProduct = 2.82e-9;
constexpr double kSecondsPerFreeWavePair = 2.9e-8;
constexpr double kSecondsPerKinematicsBin = 4.65e-9;
constexpr double kSecondsPerKinematicsComponent = 9e-10;
constexpr double kSecondsPerSeriesBin = 1.89e-9;
constexpr double kSecondsPerStep = 1.22e-5;

}  // namespace

RunCost estimate_cost(const cases::CaseSpec& spec) {
  RunCost cost;
  cost.samples_per_channel = std::llround(spec.duration * spec.output_rate_hz) + 1;

  // The wave field's sizes, from the components the run would build (cheap: O(N)).
  const WaveModelInputs in = wave_model_inputs(spec);
  const bool waves = !in.components.empty();
  if (waves) {
    std::vector<waves::LinearComponent> sorted = in.components;
    std::stable_sort(sorted.begin(), sorted.end(),
                     [](const auto& a, const auto& b) { return a.omega < b.omega; });
    const waves::detail::FrequencyGrid grid = waves::detail::frequency_grid(sorted);
    std::set<int> bins(grid.bins.begin(), grid.bins.end());
    std::vector<double> directions;
    for (const auto& c : sorted) {
      if (std::none_of(directions.begin(), directions.end(),
                       [&](double d) { return std::abs(d - c.direction) < 1e-12; })) {
        directions.push_back(c.direction);
      }
    }
    std::set<long long> deltas;
    for (const double a : directions) {
      for (const double b : directions) deltas.insert(std::llround(std::abs(a - b) * 1e12));
    }
    cost.components = static_cast<std::int64_t>(sorted.size());
    cost.frequencies = static_cast<std::int64_t>(bins.size());
    cost.directions = static_cast<std::int64_t>(directions.size());
    cost.bins = 2 * static_cast<std::int64_t>(grid.max_bin) + 1;
    if (in.options.second_order) {
      const std::int64_t nf = cost.frequencies;
      cost.pair_entries = nf * (nf + 1) / 2 * static_cast<std::int64_t>(deltas.size()) + nf;
    }
  }

  // Channels, as the runs write them (wave_run.hpp, floater_run.hpp, driver_run.hpp).
  cost.channels = static_cast<std::int64_t>(spec.gauges.size());
  if (waves && spec.wave.generation != cases::Generation::kIdeal) ++cost.channels;
  std::int64_t strips = 0;
  if (const auto floater = case_floater(spec)) {
    const std::int64_t lines = static_cast<std::int64_t>(floater->lines.size());
    cost.channels += 6 + lines;
    using cases::DriverMode;
    const DriverMode mode = spec.driver.mode;
    if (mode == DriverMode::kFree) {
      cost.channels += 6;
    } else {
      if (mode != DriverMode::kMooringOnly) cost.channels += 30;
      if (lines > 0) cost.channels += 6;
      if (mode == DriverMode::kMooringOnly && spec.driver.node_positions) {
        for (const auto& l : floater->lines) cost.channels += 3 * (l.line.segments + 1);
      }
    }
    if (mode != DriverMode::kMooringOnly) {
      hydro::MorisonParams hp;
      hp.members = floater->members;
      hp.plates = floater->plates;
      strips = static_cast<std::int64_t>(hydro::MorisonModel(hp).sample_count());
    }
    const double dt_out = 1.0 / spec.output_rate_hz;
    const double step = CoupledOptions{}.time_step;
    cost.steps =
        cost.samples_per_channel *
        std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(dt_out / step - 1e-9)));
  }
  cost.samples = cost.samples_per_channel * cost.channels;
  cost.anchors = waves ? strips + static_cast<std::int64_t>(spec.gauges.size()) : 0;

  const double n = static_cast<double>(cost.components);
  const double pair_products = cost.pair_entries > 0 ? 0.5 * n * n : 0.0;
  cost.output_bytes = kBytesPerSample * static_cast<double>(cost.samples);
  cost.wave_bytes =
      kBytesPerPairEntry * static_cast<double>(cost.pair_entries) +
      std::min(kBytesPerCoefEntry * static_cast<double>(cost.pair_entries), kMaxCoefBytes) +
      kBytesPerAnchorBin * static_cast<double>(strips) * static_cast<double>(cost.bins) +
      kBytesPerComponent * n + kBytesPerComponentPair * pair_products;
  cost.bytes = cost.output_bytes + cost.wave_bytes;
  const double kinematics_samples = spec.duration / CoupledOptions{}.kinematics_interval;
  const bool free_waves = spec.wave.generation != cases::Generation::kIdeal;
  cost.seconds =
      kSecondsPerPairProduct * static_cast<double>(cost.anchors) * pair_products +
      (free_waves ? kSecondsPerFreeWavePair * pair_products : 0.0) +
      kSecondsPerKinematicsBin * kinematics_samples * static_cast<double>(strips) *
          static_cast<double>(cost.bins) +
      kSecondsPerKinematicsComponent * kinematics_samples * static_cast<double>(strips) * n +
      kSecondsPerSeriesBin * static_cast<double>(cost.samples_per_channel) *
          static_cast<double>(spec.gauges.size()) * static_cast<double>(cost.bins) +
      kSecondsPerStep * static_cast<double>(cost.steps);
  return cost;
}

std::string format_bytes(double bytes) {
  const char* units[] = {"B", "kB", "MB", "GB", "TB"};
  int u = 0;
  while (bytes >= 1000.0 && u < 4) {
    bytes /= 1000.0;
    ++u;
  }
  char text[32];
  std::snprintf(text, sizeof text, bytes < 10.0 && u > 0 ? "%.1f %s" : "%.0f %s", bytes, units[u]);
  return text;
}

}  // namespace basintwin::sim
