// Readable log lines on stderr ("2026-12-13T07:52:29Z executor: run 12 FAILED: ..."),
// whole lines even when several threads log at once.
#pragma once

#include <string_view>

namespace basintwin::server {

void log_line(std::string_view component, std::string_view message);

}  // namespace basintwin::server
