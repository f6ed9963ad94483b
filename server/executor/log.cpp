#include "server/executor/log.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <mutex>
#include <string>

#include "server/storage/store.hpp"

namespace basintwin::server {

void log_line(std::string_view component, std::string_view message) {
  static std::mutex mutex;
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", &utc);
  std::string line =
      std::string(stamp) + " " + std::string(component) + ": " + std::string(message) + "\n";
  std::lock_guard lock(mutex);
  std::fwrite(line.data(), 1, line.size(), stderr);
  std::fflush(stderr);
}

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
