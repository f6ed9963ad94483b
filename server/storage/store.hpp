// The server's durable state: one SQLite database file in the data directory holding runs,
// batches, channels (float64 BLOBs, chunked), decompositions and summaries.
//
// Durability: WAL journal with synchronous=FULL, so a write the store has returned from
// survives a crash or power loss (the queue is acknowledged to clients only after that).
// synchronous is a per-connection setting, so it covers the channel tables too; the cost is
// one fsync per commit, which the executor keeps rare by throttling progress writes.
// Every writer uses BEGIN IMMEDIATE.
//
// Threads: the store owns ONE connection and serialises every call with a mutex. SQLite
// allows only one writer at a time anyway, and nearly every call here writes or is short; one
// connection per thread would add SQLITE_BUSY retries between our own threads for no gain on
// a 2-core machine. Long reads (a large channel) are split by the caller into chunk-sized
// read_samples() calls so that writers are never blocked for long.
#pragma once

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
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
};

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
};

struct BatchFilter {
  std::optional<RunState> state = std::nullopt;
  std::optional<BatchKind> kind = std::nullopt;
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

  // --- Queue transitions (each returns false when the run was not in the source state) -----
  std::int64_t count_queued();
  // QUEUED runs in submission order.
  std::vector<std::int64_t> queued_run_ids();
  // Start-up after a crash: every RUNNING run goes back to QUEUED (progress 0). Returns how
  // many.
  int requeue_interrupted();
  // QUEUED -> RUNNING.
  bool mark_running(std::int64_t run_id);
  // RUNNING: progress in [0, 1].
  bool update_progress(std::int64_t run_id, double fraction);
  // RUNNING -> SUCCEEDED with the run's channels (and the engine version that made them,
  // when not empty).
  bool complete_run(std::int64_t run_id, const std::vector<Channel>& channels,
                    const std::string& engine_version);
  // RUNNING -> FAILED with the error.
  bool fail_run(std::int64_t run_id, const std::string& error);
  // QUEUED or RUNNING -> CANCELLED.
  bool cancel_run(std::int64_t run_id);
  // RUNNING -> QUEUED (a drain that interrupted the run; it runs again at next start).
  bool requeue_run(std::int64_t run_id);

  // --- Reads -----------------------------------------------------------------------------
  std::optional<RunRecord> get_run(std::int64_t run_id);
  // Runs matching the filter with id > after_id, in id order, at most limit of them.
  std::vector<RunRecord> list_runs(const RunFilter& filter, std::int64_t after_id, int limit);
  std::optional<BatchRecord> get_batch(std::int64_t batch_id);
  std::vector<BatchRecord> list_batches(const BatchFilter& filter, std::int64_t after_id,
                                        int limit);
  // The members of one group, in phase order.
  std::vector<RunRecord> group_runs(std::int64_t batch_id, int group_index);
  // A SUCCEEDED run whose canonical spec and engine version are these (the oldest one, and
  // never itself a reuse), for result reuse.
  std::optional<std::int64_t> find_reusable_run(const std::string& spec_hash,
                                                const std::string& engine_version,
                                                const std::string& spec_json);

  // --- Channels --------------------------------------------------------------------------
  std::vector<ChannelInfo> list_channels(ChannelOwner owner);
  std::optional<ChannelInfo> find_channel(ChannelOwner owner, const std::string& name);
  // The whole channel, its checksum verified (throws std::runtime_error on a mismatch).
  std::optional<Channel> read_channel(ChannelOwner owner, const std::string& name);
  // Samples [first, first + count) of a stored channel, clipped to its length, reading only
  // the chunks they lie in.
  std::vector<double> read_samples(std::int64_t channel_id, std::int64_t first, std::int64_t count);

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

 private:
  void insert_channels_locked(ChannelOwner owner, const std::vector<Channel>& channels);
  void refresh_batch_locked(std::int64_t batch_id);
  std::optional<std::int64_t> batch_of_run_locked(std::int64_t run_id);
  std::optional<BatchRecord> get_batch_locked(std::int64_t batch_id);
  bool transition_locked(std::int64_t run_id, const char* sql_update);

  std::filesystem::path path_;
  StoreOptions options_;
  std::mutex mutex_;
  sqlite::Connection connection_;
};

}  // namespace basintwin::server
