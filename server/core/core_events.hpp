// What a room of the core tells the rest of it after changing the store: the one way a
// change reaches watchers, the log, the decompositions and the run backend. ServiceCore
// implements it; the rooms (leases, uploads) hold a reference.
#pragma once

#include <cstdint>

namespace basintwin::server {

struct RunRecord;

class CoreEvents {
 public:
  // The run's stored record changed; `run` is the record the store's write returned. Publish
  // it (and its batch) to watchers, log a state change, and decompose its group when the run
  // SUCCEEDED.
  virtual void run_changed(const RunRecord& run) = 0;
  // The run is QUEUED (again): hand it to the run backend.
  virtual void enqueue(std::int64_t run_id) = 0;

 protected:
  ~CoreEvents() = default;
};

}  // namespace basintwin::server
