// `basintwin-server decompose`: harmonic decomposition of crest/trough (or four-phase) CSV
// records into parts and a JSON summary, offline (engine/analysis, docs/analysis.md).
#pragma once

#include <CLI/CLI.hpp>

namespace basintwin::server {

void register_decompose_command(CLI::App& app);

}  // namespace basintwin::server
