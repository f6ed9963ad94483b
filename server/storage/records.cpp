#include "server/storage/records.hpp"

#include <array>
#include <chrono>
#include <utility>

namespace basintwin::server {

namespace {

template <typename Enum, std::size_t N>
std::optional<Enum> parse(const std::array<std::pair<Enum, std::string_view>, N>& names,
                          std::string_view text) {
  for (const auto& [value, name] : names) {
    if (name == text) return value;
  }
  return std::nullopt;
}

template <typename Enum, std::size_t N>
std::string_view name_of(const std::array<std::pair<Enum, std::string_view>, N>& names,
                         Enum value) {
  for (const auto& [candidate, name] : names) {
    if (candidate == value) return name;
  }
  return "UNKNOWN";
}

constexpr std::array<std::pair<RunState, std::string_view>, 5> kRunStates{{
    {RunState::kQueued, "QUEUED"},
    {RunState::kRunning, "RUNNING"},
    {RunState::kSucceeded, "SUCCEEDED"},
    {RunState::kFailed, "FAILED"},
    {RunState::kCancelled, "CANCELLED"},
}};
constexpr std::array<std::pair<RunSource, std::string_view>, 2> kRunSources{{
    {RunSource::kSimulated, "SIMULATED"},
    {RunSource::kMeasured, "MEASURED"},
}};
constexpr std::array<std::pair<BatchKind, std::string_view>, 4> kBatchKinds{{
    {BatchKind::kSingle, "single"},
    {BatchKind::kPair, "pair"},
    {BatchKind::kFourPhase, "four_phase"},
    {BatchKind::kSweep, "sweep"},
}};
constexpr std::array<std::pair<DecompositionState, std::string_view>, 3> kDecompositionStates{{
    {DecompositionState::kPending, "PENDING"},
    {DecompositionState::kSucceeded, "SUCCEEDED"},
    {DecompositionState::kFailed, "FAILED"},
}};

}  // namespace

std::string_view to_string(RunState state) { return name_of(kRunStates, state); }
std::string_view to_string(RunSource source) { return name_of(kRunSources, source); }
std::string_view to_string(BatchKind kind) { return name_of(kBatchKinds, kind); }
std::string_view to_string(DecompositionState state) {
  return name_of(kDecompositionStates, state);
}

std::optional<RunState> parse_run_state(std::string_view text) { return parse(kRunStates, text); }
std::optional<RunSource> parse_run_source(std::string_view text) {
  return parse(kRunSources, text);
}
std::optional<BatchKind> parse_batch_kind(std::string_view text) {
  return parse(kBatchKinds, text);
}
std::optional<DecompositionState> parse_decomposition_state(std::string_view text) {
  return parse(kDecompositionStates, text);
}

bool is_terminal(RunState state) {
  return state == RunState::kSucceeded || state == RunState::kFailed ||
         state == RunState::kCancelled;
}

TimestampMs now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace basintwin::server
