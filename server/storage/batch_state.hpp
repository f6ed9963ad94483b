// A batch's state from its members' (a pure function; the store applies it after every
// change of a member or a decomposition, in the same transaction).
#pragma once

#include <array>
#include <cstdint>

#include "server/storage/records.hpp"

namespace basintwin::server {

struct BatchCounts {
  BatchKind kind = BatchKind::kSingle;
  // Groups, and the runs the batch will have (phases x groups; an upload may still be to
  // come).
  std::int64_t groups = 0;
  std::int64_t expected_runs = 0;
  // Members by state, indexed by RunState.
  std::array<std::int64_t, 5> runs = {};
  std::int64_t decompositions_succeeded = 0;
  std::int64_t decompositions_failed = 0;
  std::int64_t& operator[](RunState state) { return runs[static_cast<std::size_t>(state)]; }
  std::int64_t operator[](RunState state) const { return runs[static_cast<std::size_t>(state)]; }
};

// QUEUED until any member starts or ends; RUNNING while members are active or missing (an
// upload still to come) or a group's decomposition is still to be computed; then FAILED if
// any member or decomposition failed, CANCELLED if any member was cancelled, SUCCEEDED
// otherwise. A single run's batch needs no decomposition.
RunState batch_state(const BatchCounts& counts);

}  // namespace basintwin::server
