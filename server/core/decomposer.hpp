// Decompositions, computed in the background: when every member of a group has SUCCEEDED,
// the PairAnalyzer decomposes it on the work pool and its parts and summary are stored in
// one transaction, without being asked. Exactly one of concurrent schedulers computes a
// group (the store's claim); a crash in between is found again at start().
#pragma once

#include <cstdint>

#include "server/common/work_pool.hpp"
#include "server/core/interfaces.hpp"
#include "server/core/publisher.hpp"
#include "server/storage/store.hpp"

namespace basintwin::server {

class Decomposer {
 public:
  Decomposer(Store& store, PairAnalyzer& analyzer, Publisher& publisher, int threads)
      : store_(store), analyzer_(analyzer), publisher_(publisher), pool_(threads) {}

  // Drops the claims of decompositions a crash interrupted and starts the pool.
  void start();
  // Schedules every group of an unfinished batch (a decomposition that a crash interrupted,
  // or a group that completed without one).
  void schedule_unfinished();
  // Lets decompositions in flight finish; nothing new starts. Idempotent.
  void shutdown() { pool_.shutdown(); }

  // Decomposes the group on the pool if it is complete and nobody has claimed it.
  void schedule(std::int64_t batch_id, int group_index);
  // Every group of the batch (a new pair or sweep whose members may all be reused).
  void schedule_batch(const BatchRecord& batch);

 private:
  void decompose_if_complete(std::int64_t batch_id, int group_index);

  Store& store_;
  PairAnalyzer& analyzer_;
  Publisher& publisher_;
  WorkPool pool_;
};

}  // namespace basintwin::server
