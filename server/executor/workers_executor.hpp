// The `workers` run backend (`serve --executor workers`): this process runs no engine.
// QUEUED runs wait in the store until a `basintwin-server worker --pull` (or `--run ID`)
// process leases one over basintwin.v1.WorkerService; leases, their renewal and expiry are
// the core's (ServiceCore::lease_run, reap_expired_leases), so this backend only has to
// requeue at start what a local executor of an earlier process left RUNNING, and report
// how many runs are out on leases.
#pragma once

#include <atomic>

#include "server/core/run_executor.hpp"
#include "server/storage/store.hpp"

namespace basintwin::server {

class WorkersRunExecutor final : public RunExecutor {
 public:
  WorkersRunExecutor(Store& store, RunListener listener);

  // Requeues runs an earlier local executor left RUNNING (no lease); leased runs stay with
  // their workers. Returns how many were requeued.
  int recover() override;
  // Nothing to do: the run waits in the store for a worker's LeaseRun.
  void enqueue(std::int64_t run_id) override;
  // The cancellation reaches the worker through its lease (ReportProgress answers
  // cancelled); nothing runs here, hence false.
  bool request_cancel(std::int64_t run_id) override;
  // Leased runs stay with their workers (they renew against the next server process).
  void shutdown(std::chrono::milliseconds grace) override;
  // Runs RUNNING under a worker lease.
  int running_count() const override;

 private:
  Store& store_;
  RunListener listener_;
};

}  // namespace basintwin::server
