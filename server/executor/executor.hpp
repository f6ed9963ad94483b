// The local run backend (`serve --executor local`, the default): a Boost.Asio thread pool
// of N workers that takes QUEUED runs from the store, runs them on the injected RunEngine
// in this process and stores what they produce.
//
// The queue itself is the database (runs in state QUEUED, in id order), so it is as
// durable as the store: the executor only holds run ids in flight. Its guarantees:
// - progress is stored and published at most every progress_interval and only after a
//   change of at least progress_step (and always at completion);
// - a cancelled run stops at the engine's next cancellation check and ends CANCELLED;
// - a run whose engine throws, or whose output cannot be stored, ends FAILED with the
//   message; nothing a run does takes the process down;
// - at start-up, runs left RUNNING by a crash or kill of a local executor (runs with no
//   remote lease) are queued again (recover());
// - shutdown(grace) stops taking runs, lets running runs finish within the grace period,
//   then interrupts the rest and puts them back to QUEUED for the next start.
#pragma once

#include <atomic>
#include <boost/asio/thread_pool.hpp>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>

#include "server/core/interfaces.hpp"
#include "server/core/run_executor.hpp"
#include "server/storage/store.hpp"

namespace basintwin::server {

struct ExecutorOptions {
  // Worker threads, each running one run at a time. Must be in [1, 256].
  int workers = 2;
  // Smallest wall-time interval between two stored progress updates of one run.
  std::chrono::milliseconds progress_interval{250};
  // Smallest change of the progress fraction worth storing, in (0, 1].
  double progress_step = 0.01;
  // Wall-time limit of one run; a run past it is stopped (through the engine's cancellation
  // check) and stored FAILED with a message naming the limit. 0: no limit. >= 0.
  std::chrono::milliseconds run_time_limit{0};
  // Where runs that start external programs keep their work directories (RunContext's
  // work_root; `serve` gives <data dir>/cfd). Empty: the engine's default.
  std::filesystem::path work_root{};
};

// Throws std::invalid_argument naming the field, its value and the allowed range.
void validate(const ExecutorOptions& options);

class LocalRunExecutor final : public RunExecutor {
 public:
  // The listener is called on a worker thread after every stored change of a run (state or
  // progress). It must not block for long: it holds up that worker.
  LocalRunExecutor(Store& store, RunEngine& engine, ExecutorOptions options, RunListener listener);
  // Shuts down with no grace period.
  ~LocalRunExecutor() override;
  LocalRunExecutor(const LocalRunExecutor&) = delete;
  LocalRunExecutor& operator=(const LocalRunExecutor&) = delete;

  // Starts the executor: queues again every run left RUNNING with no remote lease (by a
  // crash) and posts every QUEUED run. Returns how many runs were requeued. Call once.
  int recover() override;
  // Posts a QUEUED run to the pool. Ignored before recover() (which finds it in the store)
  // and once shutdown has begun (the run stays QUEUED and runs after the next start).
  void enqueue(std::int64_t run_id) override;
  // Asks a running run to stop. False when the run is not running here.
  bool request_cancel(std::int64_t run_id) override;
  // Stops taking runs; waits up to grace for running runs; interrupts the others (back to
  // QUEUED) and joins the workers. Idempotent.
  void shutdown(std::chrono::milliseconds grace) override;
  // Runs currently executing.
  int running_count() const override;

 private:
  struct Job {
    std::atomic<bool> cancel{false};
    std::atomic<bool> interrupt{false};
  };
  void execute(std::int64_t run_id);
  // Runs the engine on a run this executor just marked RUNNING (the record that write returned).
  void run_claimed(const RunRecord& run, Job& job);
  // Hands a record a store write returned to the listener; nothing when the write changed
  // nothing (nullopt).
  void notify(const std::optional<RunRecord>& run);

  Store& store_;
  RunEngine& engine_;
  ExecutorOptions options_;
  RunListener listener_;
  boost::asio::thread_pool pool_;
  std::atomic<bool> started_{false};
  std::atomic<bool> stopping_{false};
  bool joined_ = false;
  mutable std::mutex mutex_;
  std::condition_variable idle_;
  std::map<std::int64_t, std::shared_ptr<Job>> jobs_;
};

// The local backend as the core's factory (what `serve --executor local` passes, and what
// tests of the core use). Validates the options now (std::invalid_argument naming the field).
RunExecutorFactory local_executor_factory(ExecutorOptions options = {});

}  // namespace basintwin::server
