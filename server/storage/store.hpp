// The server's durable state: one SQLite database file in the data directory holding runs,
// batches, channels (float64 BLOBs, chunked), decompositions and summaries.
//
// Durability: WAL journal with synchronous=FULL, so a write the store has returned from
// survives a crash or power loss (the queue is acknowledged to clients only after that).
// synchronous is a per-connection setting, so it covers the channel tables too; the cost is
// one fsync per commit, which the executor keeps rare by throttling progress writes.
// Every writer uses BEGIN IMMEDIATE.
//
// Threads: ONE writer connection, every write call serialised by a mutex (SQLite admits one
// writer at a time anyway; one writer connection per thread would only add SQLITE_BUSY
// retries among our own threads). Read calls go to a small pool of read-only connections
// (StoreOptions::read_connections): in WAL mode a reader works on the last committed
// snapshot and neither waits for a write transaction nor blocks one, so fetching a stored run
// does not queue behind a decomposition or an upload being written. A read call sees every
// write call that returned before it started. With read_connections = 0 reads share the
// writer's connection and mutex.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "server/storage/channel.hpp"
#include "server/storage/records.hpp"
#include "server/storage/sqlite.hpp"

namespace basintwin::server {

struct StoreOptions {
  // Samples per stored chunk (one BLOB row). 65536 float64 = 512 KiB: big enough that a
  // 60 s run at 200 Hz (12000 samples) is one row, small enough that streaming a long record
  // reads it piece by piece. Must be >= 1.
  std::int64_t chunk_samples = 65536;
  // Read-only connections for the read calls (get_run, list_*, find_channel, read_channel,
  // read_samples, decompositions...), in [0, kMaxReadConnections]. Each costs an open file
  // and up to its page cache (a few MiB). 0: reads use the writer's connection and wait for
  // its mutex (the behaviour before the pool).
  int read_connections = 2;
  // Test hook: called inside a write transaction right after a set of channels was inserted,
  // before the commit, with the writer's mutex held (tests hold a write open with it).
  std::function<void()> on_channels_written = {};
  // Test hook: called inside delete_batches' transaction after every row is deleted, before
  // the commit (a test kills the process there).
  std::function<void()> on_batches_deleted = {};
};

inline constexpr int kMaxReadConnections = 64;

// A run to insert. The store sets id, state (QUEUED, or SUCCEEDED when reused_from is set),
// progress and timestamps.
struct NewRun {
  int group_index = 0;
  std::string case_name = {};
  double phase_deg = 0.0;
  RunSource source = RunSource::kSimulated;
  std::string spec_json = {};
  std::string spec_hash = {};
  std::string engine_version = {};
  std::optional<std::int64_t> reused_from = {};
};

struct NewBatch {
  BatchKind kind = BatchKind::kSingle;
  std::string label = {};
  std::vector<double> phases_deg = {};
  int group_count = 1;
  std::string request_json = "{}";
};

struct RunFilter {
  std::optional<RunState> state = std::nullopt;
  std::optional<std::int64_t> batch_id = std::nullopt;
  std::optional<std::string> case_name = std::nullopt;
  // Only ids below this one (> 0).
  std::optional<std::int64_t> before_id = std::nullopt;
};

struct BatchFilter {
  std::optional<RunState> state = std::nullopt;
  std::optional<BatchKind> kind = std::nullopt;
  // Only ids below this one (> 0).
  std::optional<std::int64_t> before_id = std::nullopt;
};

// Order of a listing: by id (submission order), oldest or newest first.
enum class ListOrder { kOldestFirst, kNewestFirst };

// A worker lease on a run (basintwin.v1.WorkerService): the run is RUNNING and only calls
// carrying lease_id may change it, until expires_at unless renewed.
struct LeaseGrant {
  RunRecord run;
  std::string lease_id;
  TimestampMs expires_at = 0;
};

// Outcome of lease_run.
struct LeaseOffer {
  enum class Status {
    kLeased,         // grant holds the lease
    kNothingQueued,  // no run id was given and no run is QUEUED
    kNoSuchRun,      // the given run id does not exist
    kNotQueued,      // the given run is not QUEUED (state says what it is)
  };
  Status status = Status::kNothingQueued;
  LeaseGrant grant = {};
  RunState state = RunState::kQueued;
};

// Outcome of a call made under a lease.
enum class LeaseStatus {
  kHeld,       // the lease is the run's and valid; the call was applied
  kCancelled,  // the lease is the run's but a user cancelled the run: stop, nothing written
  kLost,       // not (or no longer) the run's valid lease: expired, re-leased, run ended
  kRejected,   // the lease is held but the request cannot be applied (reason says why)
};
struct LeaseReply {
  LeaseStatus status = LeaseStatus::kLost;
  // Why the call was not applied (kLost, kRejected, kCancelled), naming the run and lease.
  std::string reason;
  // The lease's expiry after the call [Unix ms] (kHeld).
  TimestampMs expires_at = 0;
  // Samples staged under the lease after the call (stage_channels).
  std::int64_t staged_samples = 0;
  // The run as the call left it, when the call changed it (renew_lease, complete_leased and
  // fail_leased with kHeld); nullopt otherwise.
  std::optional<RunRecord> run;
};

// One lease that expire_leases ended.
struct ExpiredLease {
  std::int64_t run_id = 0;
  // Back to QUEUED (true) or FAILED because attempts reached max_attempts.
  bool requeued = false;
  int attempts = 0;
  std::string worker;
  // The run as the expiry left it (QUEUED again or FAILED).
  std::optional<RunRecord> run;
};

// A batch that delete_batches keeps, and why (naming the runs or batches that hold it).
struct KeptBatch {
  std::int64_t batch_id = 0;
  std::string reason;
};

// What delete_batches removed (or, in a dry run, would remove).
struct DeletionReport {
  bool dry_run = false;
  std::vector<std::int64_t> batch_ids;
  std::vector<std::int64_t> run_ids;
  int decompositions = 0;
  // Stored sample bytes of the deleted channels (the runs' own, not reused ones, the
  // decomposition parts, channels staged under leases) [B].
  std::int64_t sample_bytes = 0;
  // The database file with its write-ahead log before and after [B] (after: equal to before
  // in a dry run).
  std::int64_t file_bytes_before = 0;
  std::int64_t file_bytes_after = 0;
  // Batches asked for that are kept, with the reason.
  std::vector<KeptBatch> kept;
};

// Which batches prune considers: all criteria given must hold (unset ones hold).
struct PruneFilter {
  // Submitted before this time [Unix ms].
  std::optional<TimestampMs> created_before = std::nullopt;
  // The batch's state is one of these (terminal states only).
  std::vector<RunState> states = {};
  // One of these batches.
  std::vector<std::int64_t> batch_ids = {};
};

// Database file name inside the data directory.
inline constexpr const char* kDatabaseFileName = "basintwin.db";

class Store {
 public:
  // Opens (creating if needed) DATA_DIR/basintwin.db and migrates it to the current schema.
  // Throws sqlite::Error, or std::runtime_error if the file has a newer schema than this
  // build knows.
  explicit Store(const std::filesystem::path& data_dir, StoreOptions options = {});

  // The schema version of the open database (PRAGMA user_version).
  int schema_version();
  // The schema version this build migrates to.
  static int latest_schema_version();
  // PRAGMA integrity_check: "ok" when the file is sound.
  std::string integrity_check();
  // PRAGMA synchronous of the store's own connection (a per-connection setting): 2 is FULL.
  int synchronous_level();
  const std::filesystem::path& database_path() const { return path_; }

  // --- Submission -------------------------------------------------------------------------
  // Inserts a batch and its runs in one transaction. When max_queued is given and the
  // QUEUED runs plus the new QUEUED ones would exceed it, nothing is written and the result
  // is std::nullopt (the queue is full).
  std::optional<BatchRecord> create_batch(const NewBatch& batch, const std::vector<NewRun>& runs,
                                          std::optional<std::int64_t> max_queued = std::nullopt);
  // Inserts a MEASURED run, already SUCCEEDED, with its channels, in one transaction. Returns
  // std::nullopt when the batch already has a run at (group_index, phase_deg).
  std::optional<std::int64_t> insert_measured_run(std::int64_t batch_id, const NewRun& run,
                                                  const std::vector<Channel>& channels);

  // --- Queue transitions --------------------------------------------------------------------
  // Each returns the run as the transition left it (UPDATE ... RETURNING, so no read follows),
  // or nullopt when the run was not in the source state (or does not exist).
  std::int64_t count_queued();
  // QUEUED runs in submission order.
  std::vector<std::int64_t> queued_run_ids();
  // Start-up after a crash: every RUNNING run that has no remote lease (the local executor
  // was running it) goes back to QUEUED (progress 0). Returns their ids in id order.
  std::vector<std::int64_t> requeue_interrupted();
  // QUEUED -> RUNNING on the local executor (no lease; attempts + 1).
  std::optional<RunRecord> mark_running(std::int64_t run_id);
  // RUNNING: progress in [0, 1].
  std::optional<RunRecord> update_progress(std::int64_t run_id, double fraction);
  // RUNNING -> SUCCEEDED with the run's channels (and the engine version that made them,
  // when not empty).
  std::optional<RunRecord> complete_run(std::int64_t run_id, const std::vector<Channel>& channels,
                                        const std::string& engine_version);
  // RUNNING -> FAILED with the error.
  std::optional<RunRecord> fail_run(std::int64_t run_id, const std::string& error);
  // QUEUED or RUNNING -> CANCELLED.
  std::optional<RunRecord> cancel_run(std::int64_t run_id);
  // RUNNING -> QUEUED (a drain that interrupted the run; it runs again at next start).
  std::optional<RunRecord> requeue_run(std::int64_t run_id);
  // QUEUED or RUNNING (locally or under a lease) -> FAILED with the error: a run backend
  // that learns the run cannot finish (its Slurm job ended FAILED, TIMEOUT, NODE_FAIL ...).
  // A worker still holding the lease is refused from then on. Nullopt when the run had ended.
  std::optional<RunRecord> fail_active(std::int64_t run_id, const std::string& error);
  // Records the backend's job id for the run (a Slurm job id). Nullopt for an unknown run.
  std::optional<RunRecord> set_executor_job(std::int64_t run_id, const std::string& job);
  // Active runs whose executor_job is not empty, in id order (a backend re-attaching).
  std::vector<RunRecord> runs_with_executor_job();

  // --- Worker leases (each call one transaction) ------------------------------------------
  // QUEUED -> RUNNING under a fresh lease of `ttl` for `worker` (attempts + 1): the given run,
  // or the first QUEUED run in id order when run_id is absent.
  LeaseOffer lease_run(std::optional<std::int64_t> run_id, const std::string& worker,
                       std::chrono::milliseconds ttl);
  // Extends a held lease by its TTL from now and, when given, stores progress in [0, 1].
  LeaseReply renew_lease(std::int64_t run_id, const std::string& lease_id,
                         std::optional<double> progress = std::nullopt);
  // Stages channels under a held lease, replacing staged channels of the same names. Nothing
  // is staged (kRejected) when the lease would then hold more than max_samples samples.
  LeaseReply stage_channels(std::int64_t run_id, const std::string& lease_id,
                            const std::vector<Channel>& channels, std::int64_t max_samples);
  // RUNNING -> SUCCEEDED under a held lease: the staged channels become the run's channels
  // (exactly as complete_run stores a local run's) with the engine version, atomically with
  // the state change. kRejected, changing nothing, when the staged channel names are not
  // exactly channel_names.
  LeaseReply complete_leased(std::int64_t run_id, const std::string& lease_id,
                             const std::vector<std::string>& channel_names,
                             const std::string& engine_version);
  // RUNNING -> FAILED with the error under a held lease, or, with give_back, RUNNING ->
  // QUEUED (the worker stopped before finishing; the attempt counts: once the run has been
  // started max_attempts times it is FAILED instead, naming the attempts).
  LeaseReply fail_leased(std::int64_t run_id, const std::string& lease_id, const std::string& error,
                         bool give_back, int max_attempts);
  // Ends every lease that expired at or before `now`: the run goes back to QUEUED, or to
  // FAILED with a reason naming its attempts once it has been started max_attempts times.
  // Staged channels of those leases are dropped.
  std::vector<ExpiredLease> expire_leases(TimestampMs now, int max_attempts);
  // Start-up: every lease of a RUNNING run gets its TTL again from now (its worker could
  // not renew while the server was down); staged channels of leases that are no longer held
  // are dropped. Returns how many leases were renewed.
  int renew_all_leases();
  // RUNNING runs under a lease.
  std::int64_t count_leased();

  // --- Reads -----------------------------------------------------------------------------
  std::optional<RunRecord> get_run(std::int64_t run_id);
  // Runs matching the filter, at most limit of them: oldest first, those with id > past_id;
  // newest first, those with id < past_id (every one when past_id is 0).
  std::vector<RunRecord> list_runs(const RunFilter& filter, std::int64_t past_id, int limit,
                                   ListOrder order = ListOrder::kOldestFirst);
  std::optional<BatchRecord> get_batch(std::int64_t batch_id);
  std::vector<BatchRecord> list_batches(const BatchFilter& filter, std::int64_t past_id, int limit,
                                        ListOrder order = ListOrder::kOldestFirst);
  // The members of one group, in phase order.
  std::vector<RunRecord> group_runs(std::int64_t batch_id, int group_index);
  // A SUCCEEDED run whose canonical spec and engine version are these (the oldest one, and
  // never itself a reuse), for result reuse.
  std::optional<std::int64_t> find_reusable_run(const std::string& spec_hash,
                                                const std::string& engine_version,
                                                const std::string& spec_json);

  // --- Retention ------------------------------------------------------------------------
  // Deletes whole batches (their runs, channels, decompositions, summaries, staged
  // channels) in one transaction, then gives the space back (incremental vacuum when the
  // file has it, and a WAL checkpoint). A batch is kept (listed in `kept`, nothing of it
  // deleted) while a member is QUEUED or RUNNING, a decomposition is PENDING or a complete
  // group still lacks its decomposition, and while a run of a batch that is not deleted
  // reuses the result of one of its runs. Unknown ids are kept with the reason "no batch
  // with that id". With dry_run nothing is written; with all_or_nothing nothing is written
  // either when any batch is kept (batch_ids is then empty and kept says why).
  DeletionReport delete_batches(const std::vector<std::int64_t>& batch_ids, bool dry_run,
                                bool all_or_nothing = false);
  // Ids of the finished batches the filter selects, in id order.
  std::vector<std::int64_t> prunable_batches(const PruneFilter& filter);
  // Size of the database file plus its write-ahead log [B].
  std::int64_t file_bytes() const;
  // PRAGMA auto_vacuum of the open file: 0 none, 1 full, 2 incremental.
  int auto_vacuum_mode();

  // --- Channels --------------------------------------------------------------------------
  std::vector<ChannelInfo> list_channels(ChannelOwner owner);
  std::optional<ChannelInfo> find_channel(ChannelOwner owner, const std::string& name);
  // The whole channel, its checksum verified (throws std::runtime_error on a mismatch).
  std::optional<Channel> read_channel(ChannelOwner owner, const std::string& name);
  // Samples [first, first + count) of a stored channel, clipped to its length, reading only
  // the chunks they lie in.
  std::vector<double> read_samples(std::int64_t channel_id, std::int64_t first, std::int64_t count);
  // Where whole channels' samples go when read as stored bytes (IEEE-754 float64,
  // little-endian whatever the host: the bytes of a packed repeated double on the wire).
  struct ChannelBytesSink {
    // Given a channel, a span of exactly info.sample_count * 8 writable bytes for it.
    std::function<std::span<std::uint8_t>(const ChannelInfo&)> place;
    // Called (when set) with each channel once its bytes are in place and verified, before
    // the next channel is read: a stream can send it while the rest is read.
    std::function<void(const ChannelInfo&)> verified = {};
  };
  struct ChannelBytesRead {
    // The channels read, in the order asked (stored order when every channel was asked).
    std::vector<ChannelInfo> channels;
    // A name asked that the owner has no channel of: nothing was read or placed, and
    // `channels` holds every channel the owner has (for the caller's message).
    std::optional<std::string> missing;
  };
  // Whole channels of one owner in ONE snapshot: `names` in that order (every channel, in
  // stored order, when empty), each one's bytes copied once, from the database pages to
  // where sink.place() says (no decoding), verified with its hash as read_channel verifies
  // (throws std::runtime_error on a mismatch or a missing chunk: the channels before it
  // were verified and handed to sink.verified, the others not).
  ChannelBytesRead read_channels_bytes(ChannelOwner owner, const std::vector<std::string>& names,
                                       const ChannelBytesSink& sink);

  // --- Decompositions --------------------------------------------------------------------
  // Claims the decomposition of a group (inserts it PENDING). False when it already exists,
  // so exactly one worker computes it.
  bool claim_decomposition(std::int64_t batch_id, int group_index,
                           const std::vector<std::int64_t>& run_ids,
                           const std::vector<double>& phases_deg);
  // PENDING -> SUCCEEDED with the parts (stored as channels) and the summary JSON.
  void complete_decomposition(std::int64_t batch_id, int group_index,
                              const std::vector<Channel>& parts, const std::string& summary_json,
                              const std::string& analyzer_version);
  void fail_decomposition(std::int64_t batch_id, int group_index, const std::string& error);
  // Start-up: deletes PENDING decompositions (claims of a process that died) so they can be
  // claimed again. Returns how many.
  int discard_pending_decompositions();
  std::optional<DecompositionRecord> get_decomposition(std::int64_t batch_id, int group_index);
  std::vector<DecompositionRecord> list_decompositions(std::int64_t batch_id);

  // --- Other tables' classes (calibration_store.hpp) --------------------------------------
  // Runs fn on the writer connection inside one BEGIN IMMEDIATE transaction under the
  // writer's mutex, committed when fn returns (rolled back when it throws).
  void write_transaction(const std::function<void(sqlite::Connection&)>& fn);
  // Runs fn on a read connection inside one snapshot, as the read calls above do.
  void read_snapshot(const std::function<void(sqlite::Connection&)>& fn);

 private:
  void insert_channels_locked(ChannelOwner owner, const std::vector<Channel>& channels);
  void refresh_batch_locked(std::int64_t batch_id);
  std::optional<BatchRecord> get_batch_locked(std::int64_t batch_id);
  // Runs read(connection) on an idle read-only connection (waiting for one when all are
  // busy), or on the writer's connection under its mutex when the pool is empty.
  template <typename Read>
  auto with_reader(Read&& read);
  // Runs one transition of a run (an UPDATE binding ?1 now, ?2 the run id, ?3 the error), drops
  // the run's staged channels and refreshes its batch, in one transaction.
  std::optional<RunRecord> transition_locked(std::int64_t run_id, const std::string& sql_update,
                                             const std::string& error = "");
  // kHeld when lease_id is the valid lease of RUNNING run_id at `now`, else why not.
  LeaseReply check_lease_locked(std::int64_t run_id, const std::string& lease_id, TimestampMs now);
  void drop_staged_locked(std::int64_t run_id);

  std::filesystem::path path_;
  StoreOptions options_;
  std::mutex mutex_;
  sqlite::Connection connection_;
  // The read pool: all connections, the idle ones, and a signal when one becomes idle.
  std::vector<std::unique_ptr<sqlite::Connection>> readers_;
  std::mutex readers_mutex_;
  std::condition_variable reader_idle_;
  std::vector<sqlite::Connection*> idle_readers_;
};

}  // namespace basintwin::server
