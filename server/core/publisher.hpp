// Publishing: what watchers see of the store. A store write returns the record it left
// (RunRecord::version counts a run's writes), and that record is handed to the watch hub
// without reading it again. Two writers of one run may hand their records over in either
// order, so records are published in version order: one older than a record already
// published is dropped. A run's state changes are logged, one line each.
#pragma once

#include <cstdint>
#include <mutex>
#include <optional>
#include <unordered_map>

#include "server/core/watch.hpp"
#include "server/storage/store.hpp"

namespace basintwin::server {

class Publisher {
 public:
  explicit Publisher(Store& store) : store_(store) {}

  // A record a store write returned: logs its state when it changed, publishes it and (to
  // the batch's watchers) its batch. False, publishing nothing, when a newer record of the run
  // was published already or is stored (its writer publishes it).
  bool run_changed(const RunRecord& run);
  // Reads a new run's record and publishes it when anyone watches it (or everything); the
  // record, or nullopt for an unknown id.
  std::optional<RunRecord> publish_new_run(std::int64_t run_id);
  void publish_batch(std::int64_t batch_id);
  bool has_batch_watchers(std::int64_t batch_id) const { return hub_.has_batch_watchers(batch_id); }

  // Logs one line when the run's state differs from the last one logged for it (queued,
  // started, queued again, and the terminal state with its error), naming the run, its case,
  // phase and batch; progress updates log nothing.
  void log_state(const RunRecord& run);

  // Calls back with the current record at once (NOT_FOUND for an unknown id), then after
  // every change, until the subscription ends.
  Subscription watch_run(std::int64_t run_id, WatchHub::RunCallback callback);
  Subscription watch_batch(std::int64_t batch_id, WatchHub::BatchCallback callback);
  // Every change of every run and batch, and (optional) every deletion; no initial snapshot.
  Subscription watch_all(WatchHub::RunCallback on_run, WatchHub::BatchCallback on_batch,
                         WatchHub::DeletedCallback on_deleted = {});
  // A deletion's batches and runs to the watchers of everything (nothing for a dry run or a
  // deletion of nothing).
  void publish_deleted(const DeletionReport& report);

 private:
  Store& store_;
  WatchHub hub_;
  // Serialises publishing so that watchers see the records of a run in version order.
  std::recursive_mutex publish_mutex_;
  // The version last published of each run not yet ended (a run's entry is dropped once its
  // terminal record is published, so this holds the active runs only).
  std::unordered_map<std::int64_t, std::int64_t> published_versions_;
  // The state last logged for each active run (terminal runs are dropped once logged).
  std::mutex state_log_mutex_;
  std::unordered_map<std::int64_t, RunState> logged_states_;
};

}  // namespace basintwin::server
