// The JSON form of a decomposition's summary, shared by `basintwin-server decompose
// --summary` and the server's stored summaries, so both say the same thing the same way.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "engine/analysis/decomposition.hpp"
#include "engine/analysis/metrics.hpp"

namespace basintwin::server {

// Members are named as in the Decomposition (file names offline, run ids in the server).
nlohmann::json summary_json(const analysis::Decomposition& d,
                            const std::vector<analysis::ChannelSummary>& summaries);

}  // namespace basintwin::server
