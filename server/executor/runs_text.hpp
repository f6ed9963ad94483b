// The runs a backend re-queued or re-attached at start, named for the server's log.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace basintwin::server {

class Store;

// "run 4 (F11, phase 0), run 5 (F11, phase 180)": the runs with their cases and phases as
// the store has them (an id the store does not know is named alone).
std::string runs_text(Store& store, const std::vector<std::int64_t>& run_ids);

}  // namespace basintwin::server
