// The service core: everything the server does, with no network. The gRPC and HTTP
// transports convert a request, call one of these methods, and map a ServiceError to their
// status (docs/server.md).
//
// ServiceCore is a facade over rooms named for what they hold, each a file pair here:
// - submissions: runs, pairs, four-phase sets and sweeps validated by the injected engine,
//   answered from a stored result when an identical canonical spec ran on the same engine
//   version (unless fresh), written durably to the store as one batch; the core publishes
//   the new records and hands the runs to the run backend. A full queue is
//   RESOURCE_EXHAUSTED and writes nothing.
// - listing: records by id and paged lists.
// - leases: the worker protocol and the reaper of expired leases.
// - decomposer: when every member of a group has SUCCEEDED, the injected PairAnalyzer
//   decomposes it on the work pool and the parts and summary are stored, without being asked.
// - results: stored channels, decompositions, windows and spectra.
// - comparisons: two runs, or two decompositions, on the reference's grid.
// - uploads: measured records become SUCCEEDED runs with source MEASURED and pair like
//   simulations.
// - retention: deletion and pruning, the batch as the unit.
// - publisher: what watchers see, in the order of the stored changes, and the state log.
// Every change a room makes to a run reaches the rest through CoreEvents (core_events.hpp),
// which this class implements: publish, log, decompose, enqueue.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/core/comparisons.hpp"
#include "server/core/core_events.hpp"
#include "server/core/decomposer.hpp"
#include "server/core/errors.hpp"
#include "server/core/interfaces.hpp"
#include "server/core/leases.hpp"
#include "server/core/listing.hpp"
#include "server/core/phases.hpp"
#include "server/core/publisher.hpp"
#include "server/core/results.hpp"
#include "server/core/retention.hpp"
#include "server/core/run_executor.hpp"
#include "server/core/service_options.hpp"
#include "server/core/submissions.hpp"
#include "server/core/uploads.hpp"
#include "server/core/watch.hpp"
#include "server/storage/store.hpp"

namespace basintwin::server {

struct SubmitResult {
  BatchRecord batch;
  // The batch's runs in (group, phase) order.
  std::vector<RunRecord> runs = {};
  // How many of them were answered from stored results.
  int reused_runs = 0;
};

class ServiceCore : private CoreEvents {
 public:
  // Opens the store in data_dir (creating it); nothing runs until start(), which makes the
  // run backend with make_executor (required: the core includes no backend; the local one
  // is local_executor_factory in server/executor/executor.hpp).
  // The engine and analyzers must outlive the core. Without a series analyzer, spectra()
  // is INTERNAL (a server built without one).
  // Throws std::invalid_argument when make_executor is empty.
  ServiceCore(const std::filesystem::path& data_dir, RunEngine& engine, PairAnalyzer& analyzer,
              RunExecutorFactory make_executor, ServiceOptions options = {},
              const SeriesAnalyzer* series = nullptr);
  // Shuts down with no grace period.
  ~ServiceCore();
  ServiceCore(const ServiceCore&) = delete;
  ServiceCore& operator=(const ServiceCore&) = delete;

  // Gives every remote lease its TTL again, makes the run backend and lets it recover
  // (the local one requeues runs interrupted by a crash and queues every QUEUED run),
  // starts the lease reaper, and computes the decompositions of groups that completed
  // without one (a crash in between). Call once; calls before it are stored and found.
  void start();
  // Stops taking work, gives running runs the grace period, requeues the rest.
  void shutdown(std::chrono::milliseconds grace);

  // --- Worker protocol (basintwin.v1.WorkerService; docs/workers.md; leases.hpp) ---------
  std::optional<WorkerLease> lease_run(std::optional<std::int64_t> run_id,
                                       const std::string& worker,
                                       std::optional<std::chrono::milliseconds> ttl) {
    return leases_.lease_run(run_id, worker, ttl);
  }
  LeaseState renew_lease(std::int64_t run_id, const std::string& lease_id,
                         std::optional<double> progress = std::nullopt) {
    return leases_.renew_lease(run_id, lease_id, progress);
  }
  void stage_channels(std::int64_t run_id, const std::string& lease_id,
                      const std::vector<Channel>& channels) {
    leases_.stage_channels(run_id, lease_id, channels);
  }
  RunRecord complete_leased(std::int64_t run_id, const std::string& lease_id,
                            const std::vector<std::string>& channel_names,
                            const std::string& engine_version) {
    return leases_.complete_leased(run_id, lease_id, channel_names, engine_version);
  }
  RunRecord fail_leased(std::int64_t run_id, const std::string& lease_id, const std::string& error,
                        bool give_back) {
    return leases_.fail_leased(run_id, lease_id, error, give_back);
  }
  // Ends expired leases; the reaper calls it every reap_interval. Returns how many it ended.
  int reap_expired_leases() { return leases_.reap_expired(); }

  // The store, for run backends that record their own bookkeeping (executor_job).
  Store& store() { return store_; }

  // --- Submissions (submissions.hpp) ------------------------------------------------------
  SubmitResult submit_run(const SubmitRunRequest& request) {
    return announce(submissions_.submit_run(request));
  }
  SubmitResult submit_pair(const SubmitPairRequest& request) {
    return announce(submissions_.submit_pair(request));
  }
  SubmitResult submit_sweep(const SubmitSweepRequest& request) {
    return announce(submissions_.submit_sweep(request));
  }

  // --- Records and lists (listing.hpp) ----------------------------------------------------
  RunRecord get_run(std::int64_t run_id) { return existing_run(store_, run_id); }
  RunPage list_runs(const ListRunsRequest& request) { return listing_.list_runs(request); }
  BatchRecord get_batch(std::int64_t batch_id) { return existing_batch(store_, batch_id); }
  BatchPage list_batches(const ListBatchesRequest& request) {
    return listing_.list_batches(request);
  }

  // Cancels a QUEUED or RUNNING run (FAILED_PRECONDITION when it already ended).
  RunRecord cancel_run(std::int64_t run_id);
  // Cancels every active member of a batch (FAILED_PRECONDITION when none is active).
  BatchRecord cancel_batch(std::int64_t batch_id);

  // --- Watching (publisher.hpp) -----------------------------------------------------------
  // Calls back with the current record at once, then after every change, until the
  // subscription ends. NOT_FOUND for an unknown id.
  Subscription watch_run(std::int64_t run_id, WatchHub::RunCallback callback) {
    return publisher_.watch_run(run_id, std::move(callback));
  }
  Subscription watch_batch(std::int64_t batch_id, WatchHub::BatchCallback callback) {
    return publisher_.watch_batch(batch_id, std::move(callback));
  }
  // Every change of state or progress of every run and batch, including the creation of
  // new ones (QUEUED, or SUCCEEDED when reused or uploaded). No initial snapshot: a client
  // subscribes first, then lists, so that nothing changes unseen in between.
  Subscription watch_all(WatchHub::RunCallback on_run, WatchHub::BatchCallback on_batch,
                         WatchHub::DeletedCallback on_deleted = {}) {
    return publisher_.watch_all(std::move(on_run), std::move(on_batch), std::move(on_deleted));
  }

  // --- Results (results.hpp) --------------------------------------------------------------
  std::vector<ChannelInfo> run_channels(std::int64_t run_id) {
    return results_.run_channels(run_id);
  }
  Channel read_run_channel(std::int64_t run_id, const std::string& name,
                           const ChannelWindow& window = {}) {
    return results_.read_run_channel(run_id, name, window);
  }
  DecompositionRecord get_decomposition(std::int64_t batch_id, int group_index = 0) {
    return results_.get_decomposition(batch_id, group_index);
  }
  DecompositionRecord decomposition_record(std::int64_t batch_id, int group_index = 0) {
    return results_.decomposition_record(batch_id, group_index);
  }
  std::vector<ChannelInfo> read_whole_run_channels(std::int64_t run_id,
                                                   const std::vector<std::string>& names,
                                                   const Store::ChannelBytesSink& sink) {
    return results_.read_whole_run_channels(run_id, names, sink);
  }
  std::vector<ChannelInfo> read_whole_decomposition_parts(std::int64_t batch_id, int group_index,
                                                          const std::vector<std::string>& names,
                                                          const Store::ChannelBytesSink& sink) {
    return results_.read_whole_decomposition_parts(batch_id, group_index, names, sink);
  }
  std::vector<ChannelInfo> decomposition_parts(std::int64_t batch_id, int group_index = 0) {
    return results_.decomposition_parts(batch_id, group_index);
  }
  Channel read_decomposition_part(std::int64_t batch_id, int group_index, const std::string& name,
                                  const ChannelWindow& window = {}) {
    return results_.read_decomposition_part(batch_id, group_index, name, window);
  }
  std::vector<SpectrumOutput> spectra(const SpectraRequest& request) {
    return results_.spectra(request);
  }

  // --- Comparisons (comparisons.hpp) ------------------------------------------------------
  std::vector<ChannelComparison> compare_runs(const CompareRequest& request) {
    return comparisons_.compare_runs(request);
  }
  std::vector<PartComparison> compare_decompositions(const DecompositionCompareRequest& request) {
    return comparisons_.compare_decompositions(request);
  }

  // --- Retention (retention.hpp) ----------------------------------------------------------
  // What was deleted is published to the watchers of everything (watch_all's on_deleted).
  DeletionReport delete_runs(const DeleteRequest& request) {
    DeletionReport report = retention_.delete_runs(request);
    publisher_.publish_deleted(report);
    return report;
  }
  DeletionReport prune(const PruneRequest& request) {
    DeletionReport report = retention_.prune(request);
    publisher_.publish_deleted(report);
    return report;
  }

  // --- Uploads (uploads.hpp) --------------------------------------------------------------
  UploadResult upload_measured(const UploadRequest& request) {
    return uploads_.upload_measured(request);
  }
  UploadResult upload_measured_csv(UploadRequest request, std::string_view csv) {
    return uploads_.upload_measured_csv(std::move(request), csv);
  }

  const ServiceOptions& options() const { return options_; }
  RunEngine& engine() { return engine_; }

  // Floaters a case may name by id beyond the engine's built-ins (serve --floaters DIR and
  // the floaters the server's calibrations fitted). A submitted spec whose "floater" is such
  // an id is canonicalised with the definition inline (so a stored run's spec carries its
  // floater). Set before start().
  using FloaterLookup = server::FloaterLookup;
  void set_floater_lookup(FloaterLookup lookup) {
    submissions_.set_floater_lookup(std::move(lookup));
  }

 private:
  // CoreEvents: publish and log the change; decompose the group of a SUCCEEDED run (on the
  // pool, so neither a request thread nor a run's worker waits for it).
  void run_changed(const RunRecord& run) override;
  void enqueue(std::int64_t run_id) override;
  // A stored submission made known: its records published (watchers of everything see them
  // before any worker changes them), its runs logged and queued, its groups scheduled.
  SubmitResult announce(const StoredSubmission& stored);

  RunEngine& engine_;
  ServiceOptions options_;
  Store store_;
  Publisher publisher_;
  Decomposer decomposer_;
  Leases leases_;
  Submissions submissions_;
  Listing listing_;
  Results results_;
  Comparisons comparisons_;
  Uploads uploads_;
  Retention retention_;
  RunExecutorFactory make_executor_;
  // Set once by start() (published before the backend recovers; see start()).
  std::unique_ptr<RunExecutor> executor_owner_;
  std::atomic<RunExecutor*> executor_{nullptr};
};

}  // namespace basintwin::server
