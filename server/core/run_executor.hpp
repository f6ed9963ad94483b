// What the service core asks of a run backend. The core owns exactly one RunExecutor: it
// tells it when a run became QUEUED and when a user cancelled one; how and where the run
// is executed is the backend's business:
// - `local` (LocalRunExecutor, server/executor/executor.hpp): a Boost.Asio pool in this
//   process runs the engine (the default);
// - `workers` (WorkersRunExecutor, server/executor/workers_executor.hpp): this process
//   runs nothing; `basintwin-server worker --pull` processes lease the QUEUED runs over
//   gRPC (basintwin.v1.WorkerService, docs/workers.md);
// - `slurm`: one Slurm job per run, each job a `worker --run ID` (docs/slurm.md).
// The core includes no backend: the composition root (`serve`) passes a RunExecutorFactory
// (make_run_executor, chosen by `serve --executor NAME`).
//
// Every state change of a run goes through the Store (the queue is the runs table); a
// backend calls its RunListener after each change it makes so that watchers see it.
// Changes that arrive over the worker protocol (leases, progress, completion) are made and
// published by the core, not by the backend.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>

namespace basintwin::server {

struct RunRecord;

class RunExecutor {
 public:
  // Called after every change a backend stored for a run (state or progress), with the run as
  // the store's write returned it. It must not block for long.
  using RunListener = std::function<void(const RunRecord& run)>;

  virtual ~RunExecutor() = default;
  // Once, at start, before any enqueue: re-queue what the last process was running here
  // (local) or re-attach to it (slurm), then take every QUEUED run. Returns how many runs
  // were re-queued. Runs RUNNING under a remote lease have had their leases renewed by the
  // core before this is called (their workers could not renew while the server was down).
  virtual int recover() = 0;
  // A run became QUEUED: newly submitted, or re-queued after its lease expired. Must not
  // block. Ignored before recover() (which finds the run in the store) and after shutdown.
  virtual void enqueue(std::int64_t run_id) = 0;
  // A user cancelled the run (the store already says CANCELLED): stop executing it if this
  // backend is. False when it is not executing it here.
  virtual bool request_cancel(std::int64_t run_id) = 0;
  // Stops taking runs; what runs here gets `grace` to finish, then goes back to QUEUED (or
  // is left to its remote worker and lease). Idempotent.
  virtual void shutdown(std::chrono::milliseconds grace) = 0;
  // Runs this backend is executing (or following) now.
  virtual int running_count() const = 0;
};

class Store;
class RunEngine;

// Makes the service's one run backend over its store; the listener publishes the backend's
// changes. Called once, by ServiceCore::start().
using RunExecutorFactory = std::function<std::unique_ptr<RunExecutor>(
    Store& store, RunEngine& engine, RunExecutor::RunListener listener)>;

}  // namespace basintwin::server
