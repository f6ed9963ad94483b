// The service core: everything the server does, with no network. The gRPC and HTTP
// transports convert a request, call one of these methods, and map a ServiceError to their
// status (docs/server.md).
//
// - Submissions are validated (the spec by the injected engine), answered from a stored
//   result when an identical canonical spec ran on the same engine version (unless fresh),
//   written durably to the store, then handed to the executor. A full queue is
//   RESOURCE_EXHAUSTED and writes nothing.
// - Pairs and four-phase sets are batches whose members differ only by the phase psi; the
//   core makes the twins itself. Sweeps expand the Cartesian product of their value lists
//   into one such group per combination.
// - When every member of a group has SUCCEEDED, the injected PairAnalyzer decomposes it and
//   the parts and summary are stored, without being asked.
// - Measured uploads become SUCCEEDED runs with source MEASURED and pair like simulations.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "server/core/errors.hpp"
#include "server/core/interfaces.hpp"
#include "server/core/watch.hpp"
#include "server/core/run_executor.hpp"
#include "server/common/work_pool.hpp"
#include "server/storage/store.hpp"

namespace basintwin::server {

// Worker leases (basintwin.v1.WorkerService, docs/workers.md).
struct LeaseOptions {
  // TTL of a lease when the worker asks for none, and the range a worker may ask for.
  std::chrono::milliseconds default_ttl{30000};
  std::chrono::milliseconds min_ttl{1000};
  std::chrono::milliseconds max_ttl{3600000};
  // Most times a run is started before an expired lease makes it FAILED. >= 1.
  int max_attempts = 3;
  // How often the reaper looks for expired leases. > 0.
  std::chrono::milliseconds reap_interval{500};
};

// Makes the service's one run backend (server/core/run_executor.hpp) over its store;
// the listener publishes the backend's changes. Called once, by start().
using RunExecutorFactory = std::function<std::unique_ptr<RunExecutor>(
    Store& store, RunEngine& engine, RunExecutor::RunListener listener)>;

struct ServiceOptions {
  // Threads of the pool for decompositions and other posted work. In [1, 256].
  int work_threads = 2;
  LeaseOptions lease = {};
  StoreOptions store = {};
  // Most QUEUED runs at once; a submission that would pass it is RESOURCE_EXHAUSTED. >= 1.
  std::int64_t max_queued_runs = 10000;
  // Most runs one submission may create (a sweep's expansion included). >= 1.
  int max_runs_per_batch = 512;
  // Most samples, over all channels, in one measured upload (8 bytes each): 2^25 samples
  // = 256 MiB. Larger uploads are RESOURCE_EXHAUSTED. >= 1.
  std::int64_t max_upload_samples = std::int64_t{1} << 25;
  // Admission: the largest run the server queues, by the engine's estimate from the spec
  // (RunEngine::estimate; docs/server.md, "Admission"): output samples over all channels and
  // estimated peak memory [B]. A run past either is INVALID_ARGUMENT naming the fields that
  // set its size. >= 1. The defaults admit every catalogue case up to the schema's limits of
  // duration (3600 s) at its own output rate, and the 2000 Hz limit for 60 s runs.
  std::int64_t max_run_samples = 50'000'000;
  double max_run_bytes = 2e9;
  // Page size when a list request gives 0, and the largest allowed.
  int default_page_size = 50;
  int max_page_size = 1000;
};

// Throws std::invalid_argument naming the field, its value and the allowed range.
void validate(const ServiceOptions& options);

// A run leased by a worker (WorkerService.LeaseRun).
struct WorkerLease {
  RunRecord run;
  std::string lease_id;
  // The lease's TTL and expiry [Unix ms]; the worker renews well before it.
  std::chrono::milliseconds ttl{0};
  TimestampMs expires_at = 0;
};

// A renewed lease (RenewLease, ReportProgress).
struct LeaseState {
  // The run was cancelled: the worker stops; nothing it sends is stored any more.
  bool cancelled = false;
  TimestampMs expires_at = 0;
};

// The two phase sets a group may have [deg].
inline const std::vector<double> kPairPhases{0.0, 180.0};
inline const std::vector<double> kFourPhases{0.0, 90.0, 180.0, 270.0};

struct SubmitRunRequest {
  // The case spec as JSON (the schema of docs/cases.md).
  std::string spec_json = {};
  // Run again even when an identical spec has a stored result.
  bool fresh = false;
  std::string label = {};
};

struct SubmitPairRequest {
  // One or more base cases; each becomes one group of phase twins.
  std::vector<std::string> base_specs_json = {};
  // kPairPhases or kFourPhases.
  std::vector<double> phases_deg = kPairPhases;
  bool fresh = false;
  std::string label = {};
};

struct SubmitSweepRequest {
  std::string base_spec_json = {};
  // Factors on the focus amplitude A [-]; spreading angles sigma_theta [deg]; peak periods
  // Tp [s]. An empty list keeps the base value; at least one list must be non-empty.
  std::vector<double> steepness_scales = {};
  std::vector<double> spreading_deg = {};
  std::vector<double> tp_s = {};
  std::vector<double> phases_deg = kPairPhases;
  bool fresh = false;
  std::string label = {};
};

struct SubmitResult {
  BatchRecord batch;
  // The batch's runs in (group, phase) order.
  std::vector<RunRecord> runs = {};
  // How many of them were answered from stored results.
  int reused_runs = 0;
};

struct ListRunsRequest {
  RunFilter filter = {};
  // 0: the default page size.
  int page_size = 0;
  // Empty for the first page, else next_page_token of the previous page (of the same order).
  std::string page_token = {};
  // Oldest first (id order, the default of clients that ask for no order) or newest first.
  ListOrder order = ListOrder::kOldestFirst;
};
struct RunPage {
  std::vector<RunRecord> runs = {};
  // Empty on the last page.
  std::string next_page_token = {};
};

struct ListBatchesRequest {
  BatchFilter filter = {};
  int page_size = 0;
  std::string page_token = {};
  ListOrder order = ListOrder::kOldestFirst;
};
struct BatchPage {
  std::vector<BatchRecord> batches = {};
  std::string next_page_token = {};
};

// A time window [s] and a decimation factor for reading a channel.
struct ChannelWindow {
  std::optional<double> start_time = {};
  std::optional<double> end_time = {};
  // Keep every n-th sample, n in [1, 1000000].
  int decimation = 1;
};

struct UploadRequest {
  // Label of the measured case, e.g. "F11-basin-run-42".
  std::string case_name = {};
  // Phase shift psi of the measured run [deg], in [0, 360).
  double phase_deg = 0.0;
  // Join an existing batch (its group group_index must want this phase), or, when absent,
  // start a new batch of new_batch_kind (single, pair or four_phase) with this run in it.
  std::optional<std::int64_t> batch_id = {};
  int group_index = 0;
  BatchKind new_batch_kind = BatchKind::kSingle;
  // Anything else the client says about the record (units, basin, date) as a JSON object.
  std::string metadata_json = "{}";
  std::vector<Channel> channels = {};
};
struct UploadResult {
  RunRecord run;
  BatchRecord batch;
};

// Amplitude spectra of channels of a run (run_id > 0) or of the parts of a decomposed group
// (batch_id > 0, group_index); exactly one of the two ids.
struct SpectraRequest {
  std::int64_t batch_id = 0;
  int group_index = 0;
  std::int64_t run_id = 0;
  // Empty: every channel (or part).
  std::vector<std::string> channels = {};
  // Highest frequency returned [Hz], >= 0; 0: up to Nyquist.
  double max_frequency_hz = 0.0;
};

// Two runs compared channel by channel over their common time span (CompareRuns).
struct CompareRequest {
  // The reference (e.g. the measured run) and the run compared with it (e.g. a simulation).
  std::int64_t run_a = 0;
  std::int64_t run_b = 0;
  // Empty: every channel both runs have, in run_a's order.
  std::vector<std::string> channels = {};
  // Window [s] within the common span; unset: the whole common span.
  std::optional<double> from_s = {};
  std::optional<double> to_s = {};
};
struct ChannelComparison {
  std::string channel;
  ComparisonOutput metrics;
  // The channel's unit ("m", "deg", "N", "N m"; "" when unknown), and whether the channel is
  // round-off in both runs beside the other compared channels of its unit (the sway of a
  // unidirectional case): its ratios (NRMSE, correlation, lag) are then ratios of round-off.
  std::string unit;
  bool negligible = false;
  // Samples compared (run_a's samples in the window) and the window's first and last
  // sample times [s].
  std::int64_t samples = 0;
  double start_time_s = 0.0;
  double end_time_s = 0.0;
};

// Two decomposed groups compared part by part (CompareDecompositions): a is the reference
// (e.g. a measured pair), b the one compared with it (e.g. the simulated pair).
struct DecompositionCompareRequest {
  std::int64_t batch_a = 0;
  int group_a = 0;
  std::int64_t batch_b = 0;
  int group_b = 0;
  // Part names ("surge.odd"); empty: every part both have, in a's order.
  std::vector<std::string> parts = {};
  // Window [s] within the common span; unset: the whole common span.
  std::optional<double> from_s = {};
  std::optional<double> to_s = {};
  // Return the series (a, b interpolated on a's grid, b - a), every decimation-th sample.
  bool include_series = false;
  int decimation = 1;
};
struct PartComparison {
  // "surge.odd", "surge", "odd".
  std::string part;
  std::string channel;
  std::string kind;
  ChannelComparison comparison;
  // The returned series' time base [s] (after decimation) and the series [channel unit].
  double start_time_s = 0.0;
  double dt_s = 0.0;
  std::vector<double> a = {};
  std::vector<double> b = {};
  std::vector<double> difference = {};
};
// Most samples over all series of one CompareDecompositions response (a, b, difference).
inline constexpr std::int64_t kMaxComparisonSeriesSamples = 262144;

// A channel compared, with the two series on a's grid (kept only when asked for).
struct ComparedSeries {
  ChannelComparison comparison;
  double dt = 0.0;
  std::vector<double> reference = {};
  std::vector<double> other = {};
};

// Deletion of runs and batches (retention; docs/server.md, "Retention"). The unit is the
// batch: a run goes only with its whole batch (a pair is never split), so naming a run of a
// multi-run batch needs every other run of that batch named too (or the batch).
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

// Response size limits of spectra(): bins per spectrum and over all spectra of a request.
inline constexpr std::int64_t kMaxSpectrumBins = 32768;
inline constexpr std::int64_t kMaxSpectraBins = 262144;

class ServiceCore {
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

  // --- Worker protocol (basintwin.v1.WorkerService; docs/workers.md) ----------------------
  // Leases the given QUEUED run (NOT_FOUND, or FAILED_PRECONDITION naming its state), or the
  // first QUEUED run (std::nullopt when none) to `worker` for ttl (absent: the default;
  // INVALID_ARGUMENT naming lease_ttl_s outside the allowed range).
  std::optional<WorkerLease> lease_run(std::optional<std::int64_t> run_id,
                                       const std::string& worker,
                                       std::optional<std::chrono::milliseconds> ttl);
  // Renews a lease and, when given, stores the run's progress. FAILED_PRECONDITION naming the
  // run and the lease when the lease is not (or no longer) the run's.
  LeaseState renew_lease(std::int64_t run_id, const std::string& lease_id,
                         std::optional<double> progress = std::nullopt);
  // Stages output channels under a lease (replacing staged ones of the same names); they
  // become the run's channels at complete_leased. INVALID_ARGUMENT for a bad channel,
  // RESOURCE_EXHAUSTED past max_upload_samples, FAILED_PRECONDITION for a lost lease or a
  // cancelled run.
  void stage_channels(std::int64_t run_id, const std::string& lease_id,
                      const std::vector<Channel>& channels);
  // Completes a leased run with exactly the staged channels named, in that order.
  RunRecord complete_leased(std::int64_t run_id, const std::string& lease_id,
                            const std::vector<std::string>& channel_names,
                            const std::string& engine_version);
  // FAILED with the error, or, with give_back, QUEUED again for another worker.
  RunRecord fail_leased(std::int64_t run_id, const std::string& lease_id,
                        const std::string& error, bool give_back);
  // Ends expired leases (re-queued or FAILED after max_attempts); the reaper calls it every
  // reap_interval. Returns how many it ended.
  int reap_expired_leases();

  // The store, for run backends that record their own bookkeeping (executor_job).
  Store& store() { return store_; }

  SubmitResult submit_run(const SubmitRunRequest& request);
  SubmitResult submit_pair(const SubmitPairRequest& request);
  SubmitResult submit_sweep(const SubmitSweepRequest& request);

  RunRecord get_run(std::int64_t run_id);
  RunPage list_runs(const ListRunsRequest& request);
  BatchRecord get_batch(std::int64_t batch_id);
  BatchPage list_batches(const ListBatchesRequest& request);

  // Cancels a QUEUED or RUNNING run (FAILED_PRECONDITION when it already ended).
  RunRecord cancel_run(std::int64_t run_id);
  // Cancels every active member of a batch (FAILED_PRECONDITION when none is active).
  BatchRecord cancel_batch(std::int64_t batch_id);

  // Calls back with the current record at once, then after every change, until the
  // subscription ends. NOT_FOUND for an unknown id.
  Subscription watch_run(std::int64_t run_id, WatchHub::RunCallback callback);
  Subscription watch_batch(std::int64_t batch_id, WatchHub::BatchCallback callback);
  // Every change of state or progress of every run and batch, including the creation of
  // new ones (QUEUED, or SUCCEEDED when reused or uploaded). No initial snapshot: a client
  // subscribes first, then lists, so that nothing changes unseen in between.
  Subscription watch_all(WatchHub::RunCallback on_run, WatchHub::BatchCallback on_batch);

  // The stored channels of a SUCCEEDED run (FAILED_PRECONDITION otherwise).
  std::vector<ChannelInfo> run_channels(std::int64_t run_id);
  // One channel of a SUCCEEDED run, windowed and decimated.
  Channel read_run_channel(std::int64_t run_id, const std::string& name,
                           const ChannelWindow& window = {});

  // The decomposition of group group_index of a pair, four-phase or sweep batch.
  // FAILED_PRECONDITION while a member is unfinished or failed, or when the analysis failed.
  DecompositionRecord get_decomposition(std::int64_t batch_id, int group_index = 0);
  // The same, but a FAILED decomposition is returned (state kFailed, its error) rather than
  // thrown; FAILED_PRECONDITION only while the group is incomplete or being computed.
  DecompositionRecord decomposition_record(std::int64_t batch_id, int group_index = 0);
  std::vector<ChannelInfo> decomposition_parts(std::int64_t batch_id, int group_index = 0);
  Channel read_decomposition_part(std::int64_t batch_id, int group_index, const std::string& name,
                                  const ChannelWindow& window = {});

  // Amplitude spectra (SeriesAnalyzer) of whole stored channels, in request order. At most
  // kMaxSpectrumBins bins per spectrum and kMaxSpectraBins in all (INVALID_ARGUMENT naming
  // max_frequency_hz or channels, with what would fit).
  std::vector<SpectrumOutput> spectra(const SpectraRequest& request);

  // Compares run_b with run_a (the reference) per channel on run_a's sampling grid: run_b
  // is linearly interpolated at run_a's sample times within the common time span (and the
  // window). FAILED_PRECONDITION when the runs share no time span or no channel.
  std::vector<ChannelComparison> compare_runs(const CompareRequest& request);

  // Deletes the named batches and the batches of the named runs, all or nothing: NOT_FOUND
  // for an unknown id, FAILED_PRECONDITION naming the run and its batch when a run of a
  // multi-run batch is named without the rest of it, and FAILED_PRECONDITION with every
  // reason when a batch must be kept (a QUEUED or RUNNING member: cancel it first; a
  // decomposition being computed; a result reused by a batch that is kept).
  DeletionReport delete_runs(const DeleteRequest& request);
  // Deletes the finished batches the criteria select; protected ones are kept and listed in
  // the report with their reason. INVALID_ARGUMENT without any criterion or for a bad one.
  DeletionReport prune(const PruneRequest& request);

  // Compares decomposition b with decomposition a part by part, each part exactly as
  // compare_runs compares a channel (a's grid, b interpolated, the same metrics, units and
  // negligible rule among the compared parts). Errors as get_decomposition for either group;
  // FAILED_PRECONDITION when they share no part or no span; INVALID_ARGUMENT naming
  // decimation or parts when the series would pass kMaxComparisonSeriesSamples.
  std::vector<PartComparison> compare_decompositions(const DecompositionCompareRequest& request);

  // Stores a measured record as a SUCCEEDED MEASURED run.
  UploadResult upload_measured(const UploadRequest& request);
  // The same from a CSV record (request.channels is ignored): errors name the line and
  // column, field "body".
  UploadResult upload_measured_csv(UploadRequest request, std::string_view csv);

  const ServiceOptions& options() const { return options_; }
  RunEngine& engine() { return engine_; }

  // Floaters a case may name by id beyond the engine's built-ins (serve --floaters DIR and
  // the floaters the server's calibrations fitted): the definition's JSON text, nullopt for
  // an id it does not know. A submitted spec whose "floater" is such an id is canonicalised
  // with the definition inline (so a stored run's spec carries its floater). Set before
  // start(); the lookup must be safe for concurrent calls.
  using FloaterLookup = std::function<std::optional<std::string>(const std::string& id)>;
  void set_floater_lookup(FloaterLookup lookup) { floater_lookup_ = std::move(lookup); }

 private:
  SubmitResult submit(const NewBatch& batch, std::vector<NewRun> runs, bool fresh);
  NewRun prepare_run(const nlohmann::json& spec, int group_index, const std::string& case_name,
                     std::string_view field);
  // A variant of `base` (a sweep combination at one phase): the engine applies the edits and
  // lets the fields its schema derives follow them.
  NewRun prepare_variant(const nlohmann::json& base, const std::vector<SpecEdit>& edits,
                         double phase_deg, int group_index, const std::string& case_name,
                         std::string_view field);
  NewRun finish_run(NewRun run, const std::function<std::string()>& canonicalize,
                    std::string_view field);
  // Refuses a run whose estimated cost passes max_run_samples or max_run_bytes.
  void admit(const std::string& canonical_spec, std::string_view field) const;
  void on_run_changed(std::int64_t run_id);
  // Logs one line when the run's state differs from the last one logged for it (queued,
  // started, queued again, and the terminal state with its error), naming the run, its case,
  // phase and batch; progress updates log nothing.
  void log_state(const RunRecord& run);
  // One line naming what a deletion removed and the file's size before and after.
  void log_deletion(const DeletionReport& report, const std::string& what);
  void publish_run(std::int64_t run_id);
  void publish_batch(std::int64_t batch_id);
  void maybe_decompose(std::int64_t batch_id, int group_index);
  void schedule_decomposition(std::int64_t batch_id, int group_index);
  Channel read_window(ChannelOwner owner, const std::string& name, const ChannelWindow& window,
                      const std::string& what);
  int page_size(int requested) const;
  // One channel of b against the same channel of a over their common span (and window), on
  // a's grid with b linearly interpolated: the comparison of compare_runs and
  // compare_decompositions. a_name, b_name name the two in messages.
  ComparedSeries compare_channel(const Channel& a, const Channel& b, const std::string& name,
                                 const std::string& a_name, const std::string& b_name,
                                 const std::optional<double>& from_s,
                                 const std::optional<double>& to_s, bool keep_series) const;

  // The spec with a floater named by a lookup id inline (unchanged otherwise).
  nlohmann::json with_named_floater(const nlohmann::json& spec) const;

  RunEngine& engine_;
  PairAnalyzer& analyzer_;
  FloaterLookup floater_lookup_;
  const SeriesAnalyzer* series_;
  ServiceOptions options_;
  Store store_;
  WatchHub hub_;
  void enqueue(std::int64_t run_id);
  void reaper_loop();

  // Serialises "read the record, publish it" so that watchers see changes in order.
  std::recursive_mutex publish_mutex_;
  // The state last logged for each active run (terminal runs are dropped once logged).
  std::mutex state_log_mutex_;
  std::unordered_map<std::int64_t, RunState> logged_states_;
  WorkPool work_pool_;
  RunExecutorFactory make_executor_;
  // Set once by start() (published before the backend recovers; see start()).
  std::unique_ptr<RunExecutor> executor_owner_;
  std::atomic<RunExecutor*> executor_{nullptr};
  std::mutex reaper_mutex_;
  std::condition_variable reaper_wake_;
  bool reaper_stop_ = false;
  std::thread reaper_;
};

}  // namespace basintwin::server
