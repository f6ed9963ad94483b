// Retention: deleting runs and batches, and pruning finished batches by age, state or id
// (docs/server.md, "Retention"). The unit is the batch: a run goes only with its whole batch
// (a pair is never split), and a batch another kept batch depends on stays.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "server/storage/store.hpp"

namespace basintwin::server {

// Deletion of runs and batches. Naming a run of a multi-run batch needs every other run of
// that batch named too (or the batch).
struct DeleteRequest {
  std::vector<std::int64_t> run_ids = {};
  std::vector<std::int64_t> batch_ids = {};
  // Report what would go, and how many bytes, without deleting.
  bool dry_run = false;
};

// Pruning: the finished batches that match every criterion given (at least one).
struct PruneRequest {
  // Submitted more than this long ago [s], >= 0.
  std::optional<double> older_than_s = {};
  // The batch's state is one of these (SUCCEEDED, FAILED, CANCELLED).
  std::vector<RunState> states = {};
  std::vector<std::int64_t> batch_ids = {};
  bool dry_run = false;
};

class Retention {
 public:
  explicit Retention(Store& store) : store_(store) {}

  // Deletes the named batches and the batches of the named runs, all or nothing: NOT_FOUND
  // for an unknown id, FAILED_PRECONDITION naming the run and its batch when a run of a
  // multi-run batch is named without the rest of it, and FAILED_PRECONDITION with every
  // reason when a batch must be kept (a QUEUED or RUNNING member: cancel it first; a
  // decomposition being computed; a result reused by a batch that is kept).
  DeletionReport delete_runs(const DeleteRequest& request);
  // Deletes the finished batches the criteria select; protected ones are kept and listed in
  // the report with their reason. INVALID_ARGUMENT without any criterion or for a bad one.
  DeletionReport prune(const PruneRequest& request);

 private:
  // One line naming what a deletion removed and the file's size before and after.
  void log_deletion(const DeletionReport& report, const std::string& what);

  Store& store_;
};

}  // namespace basintwin::server
