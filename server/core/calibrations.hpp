// Calibrations as server jobs (docs/calibration.md, "The server job"): a calibration spec
// submitted to `basintwin-server serve` is checked at once (errors name the spec field),
// stored QUEUED, and fitted in the background by the injected CalibrationEngine (Ceres over
// engine runs in the shipped server), one calibration at a time, on a thread of its own whose
// engine runs use at most `threads` threads. Progress is published per iteration (iteration,
// cost, trust-region radius, engine runs done and planned) and, throttled, per engine run;
// cancel stops the fit within about one engine step of the runs in flight; a time limit stops
// it FAILED. The result (the offline command's result.json), the cost history, the fitted
// floater and the fitted and measured curves are stored with the final state; a SUCCEEDED
// fit's floater is saved where cases submitted to this server can name it.
//
// Threads and the run queue: a calibration's engine runs do not go through the run
// executor; they run on the calibration's own threads beside the executor's workers, so a
// long fit never holds the run queue and runs never hold a fit (each gets its share of the
// cores; with the defaults, --workers 2 and --calibration-threads 2, four engine threads
// share the machine while both work). Calibrations queue behind each other (FIFO), so no
// number of them adds more than `threads` engine threads.
//
// A restart: a calibration RUNNING when the server stopped (kill -9, power loss) is QUEUED
// again and fitted from the beginning (the stored spec has everything it needs); after
// max_attempts starts it is FAILED "interrupted". A drain (SIGTERM) stops a running fit and
// queues it again the same way.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "server/core/errors.hpp"
#include "server/core/watch.hpp"
#include "server/storage/calibration_store.hpp"
#include "server/storage/channel.hpp"

namespace basintwin::server {

class ServiceCore;

// What a calibration spec may name on the server: stored runs (measured uploads or
// simulations) by id, and a stored pair batch. Throws ServiceError (NOT_FOUND,
// FAILED_PRECONDITION) with a message naming the run or batch.
class StoredRecords {
 public:
  virtual ~StoredRecords() = default;
  // Every channel of a SUCCEEDED run.
  virtual std::vector<Channel> run_channels(std::int64_t run_id) const = 0;
  // The crest (phase 0) and trough (phase 180) run ids of a pair batch's first group.
  virtual std::pair<std::int64_t, std::int64_t> pair_runs(std::int64_t batch_id) const = 0;
};

// What check() learned of a spec.
struct CalibrationSummary {
  std::string name;
  std::string base_floater;
  std::string calibrated_floater;
  int parameters = 0;
  int targets = 0;
  int cases = 0;  // distinct cases one evaluation runs
  int max_iterations = 0;
};

// Given to CalibrationEngine::run.
struct CalibrationJob {
  // True once the fit should stop (cancel, time limit, drain): the engine stops its runs in
  // flight and throws.
  std::function<bool()> cancelled;
  // Progress as a JSON object (the keys of docs/calibration.md, "Progress"); `iteration_end`
  // is true once per Ceres iteration, false for the updates between (engine runs done).
  std::function<void(const nlohmann::json& progress, bool iteration_end)> on_progress;
  // Engine runs in parallel at most.
  int threads = 1;
};

// A finished fit.
struct CalibrationOutput {
  // Ceres' FAILURE (the fit could not go on): the result is stored, the state is FAILED.
  bool failed = false;
  std::string message;      // the stop reason
  nlohmann::json result;    // the offline command's result.json value
  nlohmann::json history;   // one object per iteration
  nlohmann::json curves;    // fitted and measured series of the record and pair targets
  nlohmann::json floater;   // the fitted floater definition
  nlohmann::json progress;  // the final progress object
};

// The fitting engine and the floaters the server knows beyond the built-ins. Calls may come
// from several threads at once.
class CalibrationEngine {
 public:
  virtual ~CalibrationEngine() = default;
  // Checks a spec before it is queued, without engine runs (simulated measurements are the
  // job's): throws SpecError (server/core/interfaces.hpp) naming the first field at fault,
  // with every problem in the message. May read stored records.
  virtual CalibrationSummary check(const std::string& spec_json,
                                   const StoredRecords& records) const = 0;
  // Runs the fit. Throws on failure (the message is the calibration's error), or anything
  // once job.cancelled() is true.
  virtual CalibrationOutput run(const std::string& spec_json, const StoredRecords& records,
                                const CalibrationJob& job) = 0;
  // The definition (JSON text) of a floater the server knows by id that is not a built-in
  // (serve --floaters DIR, fitted floaters); nullopt when unknown.
  virtual std::optional<std::string> floater_definition(const std::string& id) const = 0;
  // Where an id is taken ("a built-in floater", "the floater file F"), "" when it is free.
  virtual std::string floater_taken(const std::string& id) const = 0;
  // Saves a fitted floater under its id so that cases can name it, also after a restart.
  // Throws std::runtime_error when the id is taken or the file cannot be written.
  virtual void save_floater(const std::string& id, const nlohmann::json& definition) = 0;
};

struct CalibrationOptions {
  // Engine runs of one calibration in parallel at most (a spec's solver.threads is capped
  // by it; 0 in a spec means this). >= 1.
  int threads = 2;
  // Wall-time limit of one fit [s]; a fit past it is stopped and FAILED. 0: none (the
  // spec's solver.max_wall_seconds still ends it NO_CONVERGENCE).
  double time_limit_s = 0.0;
  // Starts before an interrupted calibration is FAILED. >= 1.
  int max_attempts = 3;
  // Progress between iterations is published at most this often (and stored only per
  // iteration).
  std::chrono::milliseconds progress_interval{500};
  int default_page_size = 50;
  int max_page_size = 1000;
};

struct CalibrationPage {
  std::vector<CalibrationRecord> calibrations;
  std::string next_page_token;  // empty on the last page
};

class Calibrations {
 public:
  using Callback = std::function<void(const CalibrationRecord&)>;

  // The core supplies the store and the stored records; engine and core outlive this.
  Calibrations(ServiceCore& core, CalibrationEngine& engine, CalibrationOptions options = {});
  ~Calibrations();
  Calibrations(const Calibrations&) = delete;
  Calibrations& operator=(const Calibrations&) = delete;

  // Requeues calibrations a crash interrupted (or FAILS them after max_attempts) and starts
  // the job thread. Call once.
  void start();
  // Stops a running fit (queued again, so it starts over at the next start) and joins the
  // job thread. Idempotent.
  void shutdown();

  // Checks and queues a spec (JSON text). INVALID_ARGUMENT naming the field for a bad spec,
  // a calibrated floater id that is taken, or a stored run or batch it names that is
  // missing or unfinished.
  CalibrationRecord submit(const std::string& spec_json, const std::string& label);
  // NOT_FOUND for an unknown id. With details: the spec, result, history, floater and curves.
  CalibrationRecord get(std::int64_t id, bool details = false);
  // In id order; state filter optional; page tokens as the run lists'.
  CalibrationPage list(std::optional<RunState> state, int page_size, const std::string& page_token);
  // QUEUED: CANCELLED at once. RUNNING: the fit is stopped (within seconds) and stored
  // CANCELLED; the returned record may still say RUNNING. FAILED_PRECONDITION once it ended.
  CalibrationRecord cancel(std::int64_t id);
  // The current record at once, then after every change (state, progress), until the
  // subscription ends. NOT_FOUND for an unknown id.
  Subscription watch(std::int64_t id, Callback callback);
  // Every change of every calibration (no initial snapshot).
  Subscription watch_all(Callback callback);

  const CalibrationOptions& options() const { return options_; }

 private:
  void job_loop();
  void run_one(std::int64_t id);
  void publish(const CalibrationRecord& record);
  void publish(std::int64_t id);

  ServiceCore& core_;
  CalibrationEngine& engine_;
  CalibrationOptions options_;
  CalibrationStore store_;
  std::unique_ptr<StoredRecords> records_;

  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  bool started_ = false;
  std::thread thread_;
  // The running calibration (0: none) and why it should stop.
  std::int64_t running_ = 0;
  std::atomic<bool> cancel_requested_{false};
  std::atomic<bool> drain_requested_{false};

  struct Watcher {
    std::recursive_mutex mutex;  // held while the callback runs; reset() waits on it
    bool active = true;
    std::int64_t id = 0;  // 0: every calibration
    Callback callback;
  };
  struct Watchers {
    std::mutex mutex;
    std::uint64_t next = 1;
    std::map<std::uint64_t, std::shared_ptr<Watcher>> entries;
  };
  std::shared_ptr<Watchers> watchers_ = std::make_shared<Watchers>();
  Subscription add_watcher(std::int64_t id, Callback callback);
};

}  // namespace basintwin::server
