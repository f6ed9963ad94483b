// Readable log lines on stderr ("2026-12-13T07:52:29Z executor: run 12 FAILED: ..."),
// whole lines even when several threads log at once.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace basintwin::server {

class Store;

void log_line(std::string_view component, std::string_view message);

// "run 4 (F11, phase 0), run 5 (F11, phase 180)": the runs with their cases and phases as
// the store has them (an id the store does not know is named alone).
std::string runs_text(Store& store, const std::vector<std::int64_t>& run_ids);

}  // namespace basintwin::server
