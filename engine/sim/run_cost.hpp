// What a run will cost, from its spec alone, before it is queued (issue 22, item 2): the
// samples it records and the sizes of the wave field it prepares, and from them an estimate
// of its peak memory and its CPU time. The coefficients are measured (peak RSS with
// /usr/bin/time -v, CPU seconds) and documented in docs/server.md, "Admission"; the server
// refuses a run whose estimate exceeds its budget (serve --max-run-samples, --max-run-bytes).
#pragma once

#include <cstdint>
#include <string>

#include "engine/cases/case_spec.hpp"

namespace basintwin::sim {

struct RunCost {
  // Output: round(duration x rate) + 1 samples in each of `channels` channels.
  std::int64_t samples_per_channel = 0;
  std::int64_t channels = 0;
  std::int64_t samples = 0;  // samples_per_channel x channels
  // Wave field: linear components (frequencies x directions), distinct frequencies and
  // directions, the bins of the frequency grid (2 max_bin + 1), the second-order kernel
  // table's entries, and the points whose pair sums are precomputed (the floater's Morison
  // strips, caps and plates, plus each recorded gauge).
  std::int64_t components = 0;
  std::int64_t frequencies = 0;
  std::int64_t directions = 0;
  std::int64_t bins = 0;
  std::int64_t pair_entries = 0;
  std::int64_t anchors = 0;
  // Integration steps of a floater run (0 wave-only).
  std::int64_t steps = 0;
  // Estimated peak memory [B] and CPU time [s] of the run, the server's copies of the
  // output included.
  double bytes = 0.0;
  double seconds = 0.0;
  // The parts of `bytes`: the output channels and the wave field (kernel table, pair sums).
  double output_bytes = 0.0;
  double wave_bytes = 0.0;
};

// Throws std::invalid_argument for a case whose floater or waves cannot be built (the case
// parser refuses those first).
RunCost estimate_cost(const cases::CaseSpec& spec);

// "1.5 GB", "12 MB", "800 kB" (decimal units, 2 significant digits).
std::string format_bytes(double bytes);

}  // namespace basintwin::sim
