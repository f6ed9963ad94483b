#include "server/storage/batch_state.hpp"

namespace basintwin::server {

RunState batch_state(const BatchCounts& c) {
  const std::int64_t active = c[RunState::kQueued] + c[RunState::kRunning];
  const std::int64_t ended =
      c[RunState::kSucceeded] + c[RunState::kFailed] + c[RunState::kCancelled];
  if (active > 0 || ended < c.expected_runs) {
    return c[RunState::kRunning] > 0 || ended > 0 ? RunState::kRunning : RunState::kQueued;
  }
  if (c[RunState::kFailed] > 0 || c.decompositions_failed > 0) return RunState::kFailed;
  if (c[RunState::kCancelled] > 0) return RunState::kCancelled;
  if (c.kind != BatchKind::kSingle && c.decompositions_succeeded < c.groups) {
    return RunState::kRunning;
  }
  return RunState::kSucceeded;
}

}  // namespace basintwin::server
