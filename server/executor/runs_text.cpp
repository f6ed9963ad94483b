#include "server/executor/runs_text.hpp"

#include <cstdio>

#include "server/storage/store.hpp"

namespace basintwin::server {

std::string runs_text(Store& store, const std::vector<std::int64_t>& run_ids) {
  std::string text;
  for (const std::int64_t id : run_ids) {
    if (!text.empty()) text += ", ";
    text += "run " + std::to_string(id);
    if (const auto run = store.get_run(id)) {
      char phase[32];
      std::snprintf(phase, sizeof phase, "%g", run->phase_deg);
      text += " (" + run->case_name + ", phase " + phase + ")";
    }
  }
  return text;
}

}  // namespace basintwin::server
