#include "server/storage/store.hpp"

#include <algorithm>
#include <bit>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <nlohmann/json.hpp>
#include <xxhash.h>
#include <cmath>
#include <stdexcept>

#include "server/storage/schema.hpp"

namespace basintwin::server {

namespace {

using sqlite::Statement;
using sqlite::Transaction;

constexpr const char* kRunColumns =
    "id, batch_id, group_index, case_name, phase_deg, source, spec_json, spec_hash, "
    "engine_version, state, progress, error, created_at, started_at, finished_at, reused_from, "
    "attempts, lease_id, lease_worker, lease_expires_at, executor_job";

RunRecord read_run(const Statement& row) {
  RunRecord run;
  run.id = row.column_int(0);
  run.batch_id = row.column_int(1);
  run.group_index = static_cast<int>(row.column_int(2));
  run.case_name = row.column_text(3);
  run.phase_deg = row.column_double(4);
  run.source = parse_run_source(row.column_text(5)).value_or(RunSource::kSimulated);
  run.spec_json = row.column_text(6);
  run.spec_hash = row.column_text(7);
  run.engine_version = row.column_text(8);
  run.state = parse_run_state(row.column_text(9)).value_or(RunState::kFailed);
  run.progress = row.column_double(10);
  run.error = row.column_text(11);
  run.created_at = row.column_int(12);
  run.started_at = row.column_optional_int(13);
  run.finished_at = row.column_optional_int(14);
  run.reused_from = row.column_optional_int(15);
  run.attempts = static_cast<int>(row.column_int(16));
  run.lease_id = row.column_optional_text(17).value_or("");
  run.lease_worker = row.column_text(18);
  run.lease_expires_at = row.column_optional_int(19);
  run.executor_job = row.column_text(20);
  return run;
}

std::string_view owner_kind_name(ChannelOwnerKind kind) {
  return kind == ChannelOwnerKind::kRun ? "run" : "decomposition";
}

std::string phases_to_json(const std::vector<double>& phases) {
  return nlohmann::json(phases).dump();
}

std::vector<double> phases_from_json(const std::string& text) {
  return nlohmann::json::parse(text).get<std::vector<double>>();
}

ChannelInfo read_channel_info(const Statement& row) {
  ChannelInfo info;
  info.id = row.column_int(0);
  info.name = row.column_text(1);
  info.start_time = row.column_double(2);
  info.dt = row.column_double(3);
  info.sample_count = row.column_int(4);
  info.chunk_count = static_cast<int>(row.column_int(5));
  info.checksum = row.column_text(6);
  return info;
}

// Page cache of each read connection [KiB] (SQLite's default is 2 MiB). 16 MiB hold a
// 30-channel run and its decomposition (9 MB), so fetching a run again reads no page from
// the file; a commit by the writer empties the readers' caches (WAL: the next read
// transaction sees a changed database), which then fill again as pages are read.
constexpr int kReaderCacheKiB = 16384;

constexpr const char* kChannelColumns =
    "id, name, start_time, dt, sample_count, chunk_count, checksum, chunk_samples, data_hash";

// XXH3-64 of a channel's stored bytes, fed chunk by chunk (schema version 3: the hash reads
// verify; FNV-1a 64 stays the channel's public checksum).
class DataHash {
 public:
  DataHash() : state_(XXH3_createState()) {
    if (state_ == nullptr || XXH3_64bits_reset(state_) != XXH_OK) {
      throw std::runtime_error("cannot set up an XXH3 hash state");
    }
  }
  ~DataHash() { XXH3_freeState(state_); }
  DataHash(const DataHash&) = delete;
  DataHash& operator=(const DataHash&) = delete;
  void update(std::span<const std::uint8_t> bytes) {
    if (!bytes.empty()) XXH3_64bits_update(state_, bytes.data(), bytes.size());
  }
  std::string hex() const {
    char text[17];
    std::snprintf(text, sizeof text, "%016llx",
                  static_cast<unsigned long long>(XXH3_64bits_digest(state_)));
    return text;
  }

 private:
  XXH3_state_t* state_;
};

DecompositionRecord read_decomposition(const Statement& row) {
  DecompositionRecord record;
  record.id = row.column_int(0);
  record.batch_id = row.column_int(1);
  record.group_index = static_cast<int>(row.column_int(2));
  record.state =
      parse_decomposition_state(row.column_text(3)).value_or(DecompositionState::kFailed);
  record.run_ids = nlohmann::json::parse(row.column_text(4)).get<std::vector<std::int64_t>>();
  record.phases_deg = phases_from_json(row.column_text(5));
  record.analyzer_version = row.column_text(6);
  record.error = row.column_text(7);
  record.created_at = row.column_int(8);
  record.finished_at = row.column_optional_int(9);
  record.summary_json = row.column_optional_text(10).value_or("");
  return record;
}

constexpr const char* kDecompositionSelect =
    "SELECT d.id, d.batch_id, d.group_index, d.state, d.run_ids_json, d.phases_json, "
    "d.analyzer_version, d.error, d.created_at, d.finished_at, s.summary_json "
    "FROM decompositions d LEFT JOIN summaries s ON s.decomposition_id = d.id ";

// Stored samples are little-endian float64; read as raw bytes into doubles they need a
// byte swap only on a big-endian host.
void to_host_order(std::vector<double>& values) {
  if constexpr (std::endian::native == std::endian::big) {
    for (double& value : values) {
      value = std::bit_cast<double>(__builtin_bswap64(std::bit_cast<std::uint64_t>(value)));
    }
  }
}

// A batch record from its row and its members' (defined with the batch reads below).
std::optional<BatchRecord> read_batch(sqlite::Connection& db, std::int64_t batch_id);

bool needs_decomposition(BatchKind kind) { return kind != BatchKind::kSingle; }

// 128 random bits in hex: a lease id nobody can guess or reuse by accident.
std::string new_lease_id() {
  static std::mutex mutex;
  static std::random_device device;
  std::lock_guard lock(mutex);
  std::string id;
  for (int i = 0; i < 4; ++i) {
    char part[9];
    std::snprintf(part, sizeof part, "%08x", static_cast<unsigned>(device()));
    id += part;
  }
  return id;
}

std::string short_lease(const std::string& lease_id) {
  return lease_id.size() > 8 ? lease_id.substr(0, 8) : lease_id;
}

}  // namespace

Store::Store(const std::filesystem::path& data_dir, StoreOptions options)
    : path_(data_dir / kDatabaseFileName), options_(std::move(options)), connection_(path_) {
  if (options_.chunk_samples < 1) {
    throw std::invalid_argument(
        "StoreOptions.chunk_samples = " + std::to_string(options_.chunk_samples) + " must be >= 1");
  }
  if (options_.read_connections < 0 || options_.read_connections > kMaxReadConnections) {
    throw std::invalid_argument("StoreOptions.read_connections = " +
                                std::to_string(options_.read_connections) + " must be in [0, " +
                                std::to_string(kMaxReadConnections) + "]");
  }
  // A new file gives freed pages back to the file system (PRAGMA incremental_vacuum after a
  // deletion); the setting can only be chosen before the first table exists (an existing
  // file keeps auto_vacuum = NONE unless VACUUMed; docs/server.md, "Retention").
  if (connection_.query_int("SELECT COUNT(*) FROM sqlite_master") == 0) {
    connection_.exec("PRAGMA auto_vacuum=INCREMENTAL");
  }
  // WAL: readers never block the writer and a commit is one append to the log.
  const std::string mode = connection_.query_text("PRAGMA journal_mode=WAL");
  if (mode != "wal") throw std::runtime_error("cannot switch " + path_.string() + " to WAL mode");
  connection_.exec("PRAGMA synchronous=FULL");
  connection_.exec("PRAGMA foreign_keys=ON");

  const auto migrations = schema_migrations();
  const int latest = static_cast<int>(migrations.size());
  Transaction transaction(connection_);
  const int current = static_cast<int>(connection_.query_int("PRAGMA user_version"));
  if (current > latest) {
    throw std::runtime_error("database " + path_.string() + " has schema version " +
                             std::to_string(current) + " but this build knows versions up to " +
                             std::to_string(latest) + "; use a newer basintwin-server");
  }
  for (int version = current; version < latest; ++version) {
    connection_.exec(migrations[version]);
  }
  if (current != latest) connection_.exec("PRAGMA user_version=" + std::to_string(latest));
  transaction.commit();

  // The read pool, opened once the file has its schema (a reader that opened before the
  // migration would be told of the change anyway, but need not be).
  for (int i = 0; i < options_.read_connections; ++i) {
    readers_.push_back(
        std::make_unique<sqlite::Connection>(path_, sqlite::Connection::Access::kReadOnly));
    readers_.back()->exec("PRAGMA cache_size=-" + std::to_string(kReaderCacheKiB));
    idle_readers_.push_back(readers_.back().get());
  }
}

template <typename Read>
auto Store::with_reader(Read&& read) {
  // Every read call is one snapshot (BEGIN DEFERRED): a call that runs several statements
  // (a batch and its members, a channel and its chunks) never mixes two commits.
  const auto in_snapshot = [&](sqlite::Connection& db) {
    Transaction snapshot(db, Transaction::Mode::kDeferred);
    auto result = read(db);
    snapshot.commit();
    return result;
  };
  if (readers_.empty()) {
    std::lock_guard lock(mutex_);
    return in_snapshot(connection_);
  }
  sqlite::Connection* db = nullptr;
  {
    std::unique_lock lock(readers_mutex_);
    reader_idle_.wait(lock, [&] { return !idle_readers_.empty(); });
    db = idle_readers_.back();
    idle_readers_.pop_back();
  }
  struct GiveBack {
    Store& store;
    sqlite::Connection* db;
    ~GiveBack() {
      {
        std::lock_guard lock(store.readers_mutex_);
        store.idle_readers_.push_back(db);
      }
      store.reader_idle_.notify_one();
    }
  } give_back{*this, db};
  return in_snapshot(*db);
}

void Store::write_transaction(const std::function<void(sqlite::Connection&)>& fn) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  fn(connection_);
  transaction.commit();
}

void Store::read_snapshot(const std::function<void(sqlite::Connection&)>& fn) {
  with_reader([&](sqlite::Connection& db) {
    fn(db);
    return 0;
  });
}

int Store::schema_version() {
  std::lock_guard lock(mutex_);
  return static_cast<int>(connection_.query_int("PRAGMA user_version"));
}

int Store::latest_schema_version() { return static_cast<int>(schema_migrations().size()); }

std::string Store::integrity_check() {
  std::lock_guard lock(mutex_);
  return connection_.query_text("PRAGMA integrity_check");
}

int Store::synchronous_level() {
  std::lock_guard lock(mutex_);
  return static_cast<int>(connection_.query_int("PRAGMA synchronous"));
}

std::optional<BatchRecord> Store::create_batch(const NewBatch& batch,
                                               const std::vector<NewRun>& runs,
                                               std::optional<std::int64_t> max_queued) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  if (max_queued) {
    const std::int64_t queued =
        connection_.query_int("SELECT COUNT(*) FROM runs WHERE state = 'QUEUED'");
    const auto fresh =
        std::count_if(runs.begin(), runs.end(), [](const NewRun& run) { return !run.reused_from; });
    if (queued + fresh > *max_queued) return std::nullopt;
  }
  const TimestampMs now = now_ms();
  Statement insert_batch(
      connection_,
      "INSERT INTO batches (kind, label, phases_json, group_count, request_json, "
      "state, created_at) VALUES (?, ?, ?, ?, ?, 'QUEUED', ?)");
  insert_batch.bind(1, to_string(batch.kind))
      .bind(2, batch.label)
      .bind(3, phases_to_json(batch.phases_deg))
      .bind(4, batch.group_count)
      .bind(5, batch.request_json)
      .bind(6, now)
      .run();
  const std::int64_t batch_id = connection_.last_insert_rowid();

  Statement insert_run(connection_,
                       "INSERT INTO runs (batch_id, group_index, case_name, phase_deg, source, "
                       "spec_json, spec_hash, engine_version, state, progress, created_at, "
                       "started_at, finished_at, reused_from) "
                       "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  for (const NewRun& run : runs) {
    const bool reused = run.reused_from.has_value();
    insert_run.reset();
    insert_run.bind(1, batch_id)
        .bind(2, run.group_index)
        .bind(3, run.case_name)
        .bind(4, run.phase_deg)
        .bind(5, to_string(run.source))
        .bind(6, run.spec_json)
        .bind(7, run.spec_hash)
        .bind(8, run.engine_version)
        .bind(9, reused ? "SUCCEEDED" : "QUEUED")
        .bind(10, reused ? 1.0 : 0.0)
        .bind(11, now)
        .bind(12, reused ? std::optional<TimestampMs>(now) : std::nullopt)
        .bind(13, reused ? std::optional<TimestampMs>(now) : std::nullopt)
        .bind(14, run.reused_from)
        .run();
  }
  refresh_batch_locked(batch_id);
  auto record = get_batch_locked(batch_id);
  transaction.commit();
  return record;
}

std::optional<std::int64_t> Store::insert_measured_run(std::int64_t batch_id, const NewRun& run,
                                                       const std::vector<Channel>& channels) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  Statement taken(connection_,
                  "SELECT COUNT(*) FROM runs WHERE batch_id = ? AND group_index = ? AND "
                  "phase_deg = ? AND state != 'CANCELLED'");
  taken.bind(1, batch_id).bind(2, run.group_index).bind(3, run.phase_deg);
  taken.step();
  if (taken.column_int(0) > 0) return std::nullopt;
  const TimestampMs now = now_ms();
  Statement insert(connection_,
                   "INSERT INTO runs (batch_id, group_index, case_name, phase_deg, source, "
                   "spec_json, spec_hash, engine_version, state, progress, created_at, "
                   "started_at, finished_at) "
                   "VALUES (?, ?, ?, ?, 'MEASURED', ?, ?, ?, 'SUCCEEDED', 1, ?, ?, ?)");
  insert.bind(1, batch_id)
      .bind(2, run.group_index)
      .bind(3, run.case_name)
      .bind(4, run.phase_deg)
      .bind(5, run.spec_json)
      .bind(6, run.spec_hash)
      .bind(7, run.engine_version)
      .bind(8, now)
      .bind(9, now)
      .bind(10, now)
      .run();
  const std::int64_t run_id = connection_.last_insert_rowid();
  insert_channels_locked({ChannelOwnerKind::kRun, run_id}, channels);
  refresh_batch_locked(batch_id);
  transaction.commit();
  return run_id;
}

std::int64_t Store::count_queued() {
  return with_reader([&](sqlite::Connection& db) {
    return db.query_int("SELECT COUNT(*) FROM runs WHERE state = 'QUEUED'");
  });
}

std::vector<std::int64_t> Store::queued_run_ids() {
  return with_reader([&](sqlite::Connection& db) {
    Statement select(db, "SELECT id FROM runs WHERE state = 'QUEUED' ORDER BY id");
    std::vector<std::int64_t> ids;
    while (select.step()) ids.push_back(select.column_int(0));
    return ids;
  });
}

std::vector<std::int64_t> Store::requeue_interrupted() {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  std::vector<std::int64_t> ids;
  std::set<std::int64_t> batches;
  {
    Statement select(connection_,
                     "SELECT id, batch_id FROM runs WHERE state = 'RUNNING' AND lease_id IS NULL "
                     "ORDER BY id");
    while (select.step()) {
      ids.push_back(select.column_int(0));
      batches.insert(select.column_int(1));
    }
  }
  connection_.exec(
      "UPDATE runs SET state = 'QUEUED', progress = 0, started_at = NULL WHERE state = "
      "'RUNNING' AND lease_id IS NULL");
  for (const auto batch_id : batches) refresh_batch_locked(batch_id);
  transaction.commit();
  return ids;
}

bool Store::transition_locked(std::int64_t run_id, const char* sql_update) {
  Transaction transaction(connection_);
  Statement update(connection_, sql_update);
  update.bind(1, now_ms()).bind(2, run_id).run();
  if (connection_.changes() == 0) return false;
  drop_staged_locked(run_id);
  if (const auto batch_id = batch_of_run_locked(run_id)) refresh_batch_locked(*batch_id);
  transaction.commit();
  return true;
}

bool Store::mark_running(std::int64_t run_id) {
  std::lock_guard lock(mutex_);
  return transition_locked(
      run_id,
      "UPDATE runs SET state = 'RUNNING', started_at = ?, progress = 0, attempts = attempts + 1, "
      "lease_id = NULL, lease_worker = '', lease_expires_at = NULL, lease_ttl_ms = NULL "
      "WHERE id = ? AND state = 'QUEUED'");
}

bool Store::update_progress(std::int64_t run_id, double fraction) {
  std::lock_guard lock(mutex_);
  const double clamped = std::clamp(fraction, 0.0, 1.0);
  Statement update(connection_, "UPDATE runs SET progress = ? WHERE id = ? AND state = 'RUNNING'");
  update.bind(1, clamped).bind(2, run_id).run();
  return connection_.changes() == 1;
}

bool Store::complete_run(std::int64_t run_id, const std::vector<Channel>& channels,
                         const std::string& engine_version) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  Statement update(connection_,
                   "UPDATE runs SET state = 'SUCCEEDED', progress = 1, finished_at = ?, "
                   "engine_version = CASE WHEN ? = '' THEN engine_version ELSE ? END "
                   "WHERE id = ? AND state = 'RUNNING'");
  update.bind(1, now_ms()).bind(2, engine_version).bind(3, engine_version).bind(4, run_id).run();
  if (connection_.changes() == 0) return false;
  insert_channels_locked({ChannelOwnerKind::kRun, run_id}, channels);
  if (const auto batch_id = batch_of_run_locked(run_id)) refresh_batch_locked(*batch_id);
  transaction.commit();
  return true;
}

bool Store::fail_run(std::int64_t run_id, const std::string& error) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  Statement update(connection_,
                   "UPDATE runs SET state = 'FAILED', error = ?, finished_at = ? "
                   "WHERE id = ? AND state = 'RUNNING'");
  update.bind(1, error).bind(2, now_ms()).bind(3, run_id).run();
  if (connection_.changes() == 0) return false;
  if (const auto batch_id = batch_of_run_locked(run_id)) refresh_batch_locked(*batch_id);
  transaction.commit();
  return true;
}

bool Store::cancel_run(std::int64_t run_id) {
  std::lock_guard lock(mutex_);
  return transition_locked(run_id,
                           "UPDATE runs SET state = 'CANCELLED', finished_at = ? WHERE id = ? "
                           "AND state IN ('QUEUED', 'RUNNING')");
}

bool Store::requeue_run(std::int64_t run_id) {
  std::lock_guard lock(mutex_);
  // transition_locked binds the time first; a requeue records no time, hence "? IS NOT NULL".
  return transition_locked(run_id,
                           "UPDATE runs SET state = 'QUEUED', progress = 0, started_at = NULL "
                           "WHERE ? IS NOT NULL AND id = ? AND state = 'RUNNING'");
}

bool Store::fail_active(std::int64_t run_id, const std::string& error) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  Statement update(connection_,
                   "UPDATE runs SET state = 'FAILED', error = ?, finished_at = ? "
                   "WHERE id = ? AND state IN ('QUEUED', 'RUNNING')");
  update.bind(1, error).bind(2, now_ms()).bind(3, run_id).run();
  if (connection_.changes() == 0) return false;
  drop_staged_locked(run_id);
  if (const auto batch_id = batch_of_run_locked(run_id)) refresh_batch_locked(*batch_id);
  transaction.commit();
  return true;
}

bool Store::set_executor_job(std::int64_t run_id, const std::string& job) {
  std::lock_guard lock(mutex_);
  Statement update(connection_, "UPDATE runs SET executor_job = ? WHERE id = ?");
  update.bind(1, job).bind(2, run_id).run();
  return connection_.changes() == 1;
}

std::vector<RunRecord> Store::runs_with_executor_job() {
  return with_reader([&](sqlite::Connection& db) {
    Statement select(db, std::string("SELECT ") + kRunColumns +
                                      " FROM runs WHERE executor_job != '' AND state IN "
                                      "('QUEUED', 'RUNNING') ORDER BY id");
    std::vector<RunRecord> runs;
    while (select.step()) runs.push_back(read_run(select));
    return runs;
  });
}

void Store::drop_staged_locked(std::int64_t run_id) {
  Statement drop(connection_, "DELETE FROM staged_channels WHERE run_id = ?");
  drop.bind(1, run_id).run();
}

LeaseOffer Store::lease_run(std::optional<std::int64_t> run_id, const std::string& worker,
                            std::chrono::milliseconds ttl) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  LeaseOffer offer;
  std::int64_t id = 0;
  if (run_id) {
    Statement select(connection_, "SELECT state FROM runs WHERE id = ?");
    select.bind(1, *run_id);
    if (!select.step()) {
      offer.status = LeaseOffer::Status::kNoSuchRun;
      return offer;
    }
    offer.state = parse_run_state(select.column_text(0)).value_or(RunState::kFailed);
    if (offer.state != RunState::kQueued) {
      offer.status = LeaseOffer::Status::kNotQueued;
      return offer;
    }
    id = *run_id;
  } else {
    Statement select(connection_,
                     "SELECT id FROM runs WHERE state = 'QUEUED' ORDER BY id LIMIT 1");
    if (!select.step()) {
      offer.status = LeaseOffer::Status::kNothingQueued;
      return offer;
    }
    id = select.column_int(0);
  }
  const TimestampMs now = now_ms();
  const std::string lease_id = new_lease_id();
  const TimestampMs expires_at = now + ttl.count();
  Statement update(connection_,
                   "UPDATE runs SET state = 'RUNNING', started_at = ?, progress = 0, "
                   "attempts = attempts + 1, lease_id = ?, lease_worker = ?, "
                   "lease_expires_at = ?, lease_ttl_ms = ? WHERE id = ? AND state = 'QUEUED'");
  update.bind(1, now)
      .bind(2, lease_id)
      .bind(3, worker)
      .bind(4, expires_at)
      .bind(5, static_cast<std::int64_t>(ttl.count()))
      .bind(6, id)
      .run();
  if (connection_.changes() != 1) {
    offer.status = LeaseOffer::Status::kNothingQueued;
    return offer;
  }
  drop_staged_locked(id);
  if (const auto batch_id = batch_of_run_locked(id)) refresh_batch_locked(*batch_id);
  Statement select(connection_, std::string("SELECT ") + kRunColumns + " FROM runs WHERE id = ?");
  select.bind(1, id);
  select.step();
  offer.grant.run = read_run(select);
  offer.grant.lease_id = lease_id;
  offer.grant.expires_at = expires_at;
  offer.status = LeaseOffer::Status::kLeased;
  offer.state = RunState::kRunning;
  transaction.commit();
  return offer;
}

LeaseReply Store::check_lease_locked(std::int64_t run_id, const std::string& lease_id,
                                     TimestampMs now) {
  LeaseReply reply;
  Statement select(connection_,
                   "SELECT state, lease_id, lease_expires_at, attempts FROM runs WHERE id = ?");
  select.bind(1, run_id);
  const std::string run = "run " + std::to_string(run_id);
  const std::string lease = "lease " + short_lease(lease_id) + "...";
  if (!select.step()) {
    reply.reason = "no run with id " + std::to_string(run_id);
    return reply;
  }
  const RunState state = parse_run_state(select.column_text(0)).value_or(RunState::kFailed);
  const std::string held = select.column_optional_text(1).value_or("");
  const auto expires_at = select.column_optional_int(2);
  const auto attempts = select.column_int(3);
  if (lease_id.empty() || held != lease_id) {
    if (state == RunState::kRunning && !held.empty()) {
      reply.reason = lease + " is not the lease of " + run + ": it is held by a newer lease "
                     "(attempt " + std::to_string(attempts) + "); this lease expired";
    } else if (state == RunState::kQueued) {
      reply.reason = lease + " of " + run + " expired and the run was queued again";
    } else {
      reply.reason = lease + " is not the lease of " + run + ", which is " +
                     std::string(to_string(state));
    }
    return reply;
  }
  if (state == RunState::kCancelled) {
    reply.status = LeaseStatus::kCancelled;
    reply.reason = run + " was cancelled";
    return reply;
  }
  if (state != RunState::kRunning) {
    reply.reason = run + " is " + std::string(to_string(state)) + "; " + lease + " has ended";
    return reply;
  }
  if (!expires_at || *expires_at <= now) {
    reply.reason = lease + " of " + run + " expired " +
                   std::to_string(expires_at ? now - *expires_at : 0) +
                   " ms ago (it was not renewed in time)";
    return reply;
  }
  reply.status = LeaseStatus::kHeld;
  reply.expires_at = *expires_at;
  return reply;
}

LeaseReply Store::renew_lease(std::int64_t run_id, const std::string& lease_id,
                              std::optional<double> progress) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  const TimestampMs now = now_ms();
  LeaseReply reply = check_lease_locked(run_id, lease_id, now);
  if (reply.status != LeaseStatus::kHeld) return reply;
  Statement update(connection_,
                   "UPDATE runs SET lease_expires_at = ? + lease_ttl_ms, progress = "
                   "COALESCE(?, progress) WHERE id = ?");
  update.bind(1, now);
  if (progress && std::isfinite(*progress)) {
    update.bind(2, std::clamp(*progress, 0.0, 1.0));
  } else {
    update.bind_null(2);
  }
  update.bind(3, run_id).run();
  Statement select(connection_, "SELECT lease_expires_at FROM runs WHERE id = ?");
  select.bind(1, run_id);
  select.step();
  reply.expires_at = select.column_int(0);
  transaction.commit();
  return reply;
}

LeaseReply Store::stage_channels(std::int64_t run_id, const std::string& lease_id,
                                 const std::vector<Channel>& channels, std::int64_t max_samples) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  LeaseReply reply = check_lease_locked(run_id, lease_id, now_ms());
  if (reply.status != LeaseStatus::kHeld) return reply;
  std::set<std::string> replaced;
  std::int64_t adding = 0;
  for (const Channel& channel : channels) {
    replaced.insert(channel.name);
    adding += static_cast<std::int64_t>(channel.values.size());
  }
  std::int64_t kept = 0;
  {
    Statement staged(connection_,
                     "SELECT name, sample_count FROM staged_channels WHERE run_id = ? AND "
                     "lease_id = ?");
    staged.bind(1, run_id).bind(2, lease_id);
    while (staged.step()) {
      if (replaced.count(staged.column_text(0)) == 0) kept += staged.column_int(1);
    }
  }
  if (kept + adding > max_samples) {
    reply.status = LeaseStatus::kRejected;
    reply.staged_samples = kept;
    reply.reason = "run " + std::to_string(run_id) + " would have " +
                   std::to_string(kept + adding) + " staged samples; the limit is " +
                   std::to_string(max_samples) + " (the server's max_upload_samples)";
    return reply;
  }
  Statement insert(connection_,
                   "INSERT OR REPLACE INTO staged_channels (run_id, lease_id, name, start_time, "
                   "dt, sample_count, data) VALUES (?, ?, ?, ?, ?, ?, ?)");
  for (const Channel& channel : channels) {
    insert.reset();
    insert.bind(1, run_id)
        .bind(2, lease_id)
        .bind(3, channel.name)
        .bind(4, channel.start_time)
        .bind(5, channel.dt)
        .bind(6, static_cast<std::int64_t>(channel.values.size()))
        .bind_blob(7, encode_float64_le(channel.values))
        .run();
  }
  reply.staged_samples = kept + adding;
  transaction.commit();
  return reply;
}

LeaseReply Store::complete_leased(std::int64_t run_id, const std::string& lease_id,
                                  const std::vector<std::string>& channel_names,
                                  const std::string& engine_version) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  const TimestampMs now = now_ms();
  LeaseReply reply = check_lease_locked(run_id, lease_id, now);
  if (reply.status != LeaseStatus::kHeld) return reply;
  std::vector<Channel> channels;
  {
    Statement staged(connection_,
                     "SELECT name, start_time, dt, data FROM staged_channels WHERE run_id = ? AND "
                     "lease_id = ?");
    staged.bind(1, run_id).bind(2, lease_id);
    while (staged.step()) {
      Channel channel{staged.column_text(0), staged.column_double(1), staged.column_double(2), {}};
      append_decoded_float64_le(staged.column_blob(3), channel.values);
      channels.push_back(std::move(channel));
    }
  }
  // The run's channels in the order the worker names them (a local run's order).
  std::vector<Channel> ordered;
  std::string missing;
  for (const auto& name : channel_names) {
    const auto it = std::find_if(channels.begin(), channels.end(),
                                 [&](const Channel& c) { return c.name == name; });
    if (it == channels.end()) {
      missing += (missing.empty() ? "" : ", ") + name;
    } else {
      ordered.push_back(std::move(*it));
      channels.erase(it);
    }
  }
  if (!missing.empty() || !channels.empty()) {
    std::string extra;
    for (const auto& channel : channels) extra += (extra.empty() ? "" : ", ") + channel.name;
    reply.status = LeaseStatus::kRejected;
    reply.reason = "run " + std::to_string(run_id) + " cannot complete: " +
                   (missing.empty() ? "" : "channels named but not uploaded: " + missing) +
                   (!missing.empty() && !extra.empty() ? "; " : "") +
                   (extra.empty() ? "" : "channels uploaded but not named: " + extra);
    return reply;
  }
  Statement update(connection_,
                   "UPDATE runs SET state = 'SUCCEEDED', progress = 1, finished_at = ?, "
                   "engine_version = CASE WHEN ? = '' THEN engine_version ELSE ? END "
                   "WHERE id = ? AND state = 'RUNNING' AND lease_id = ?");
  update.bind(1, now)
      .bind(2, engine_version)
      .bind(3, engine_version)
      .bind(4, run_id)
      .bind(5, lease_id)
      .run();
  insert_channels_locked({ChannelOwnerKind::kRun, run_id}, ordered);
  drop_staged_locked(run_id);
  if (const auto batch_id = batch_of_run_locked(run_id)) refresh_batch_locked(*batch_id);
  transaction.commit();
  return reply;
}

LeaseReply Store::fail_leased(std::int64_t run_id, const std::string& lease_id,
                              const std::string& error, bool give_back, int max_attempts) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  const TimestampMs now = now_ms();
  LeaseReply reply = check_lease_locked(run_id, lease_id, now);
  if (reply.status != LeaseStatus::kHeld) return reply;
  std::string failure = error;
  if (give_back) {
    Statement attempts(connection_, "SELECT attempts, lease_worker FROM runs WHERE id = ?");
    attempts.bind(1, run_id);
    attempts.step();
    if (attempts.column_int(0) >= max_attempts) {
      give_back = false;
      failure = "the run was started " + std::to_string(attempts.column_int(0)) +
                " times (max_attempts " + std::to_string(max_attempts) +
                ") and its last worker, " + attempts.column_text(1) + ", gave it back" +
                (error.empty() ? std::string() : ": " + error);
    }
  }
  if (give_back) {
    Statement update(connection_,
                     "UPDATE runs SET state = 'QUEUED', progress = 0, started_at = NULL, "
                     "lease_id = NULL, lease_expires_at = NULL, lease_ttl_ms = NULL WHERE id = ?");
    update.bind(1, run_id).run();
  } else {
    Statement update(connection_,
                     "UPDATE runs SET state = 'FAILED', error = ?, finished_at = ? WHERE id = ?");
    update.bind(1, failure).bind(2, now).bind(3, run_id).run();
  }
  drop_staged_locked(run_id);
  if (const auto batch_id = batch_of_run_locked(run_id)) refresh_batch_locked(*batch_id);
  transaction.commit();
  return reply;
}

std::vector<ExpiredLease> Store::expire_leases(TimestampMs now, int max_attempts) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  std::vector<ExpiredLease> expired;
  std::vector<std::int64_t> batches;
  {
    Statement select(connection_,
                     "SELECT id, attempts, lease_worker, batch_id FROM runs WHERE state = "
                     "'RUNNING' AND lease_id IS NOT NULL AND lease_expires_at <= ? ORDER BY id");
    select.bind(1, now);
    while (select.step()) {
      ExpiredLease lease;
      lease.run_id = select.column_int(0);
      lease.attempts = static_cast<int>(select.column_int(1));
      lease.worker = select.column_text(2);
      lease.requeued = lease.attempts < max_attempts;
      expired.push_back(lease);
      batches.push_back(select.column_int(3));
    }
  }
  Statement requeue(connection_,
                    "UPDATE runs SET state = 'QUEUED', progress = 0, started_at = NULL, "
                    "lease_id = NULL, lease_expires_at = NULL, lease_ttl_ms = NULL WHERE id = ?");
  Statement fail(connection_,
                 "UPDATE runs SET state = 'FAILED', error = ?, finished_at = ?, "
                 "lease_expires_at = NULL WHERE id = ?");
  for (const auto& lease : expired) {
    if (lease.requeued) {
      requeue.reset();
      requeue.bind(1, lease.run_id).run();
    } else {
      fail.reset();
      fail.bind(1, "the run was started " + std::to_string(lease.attempts) +
                       " times (max_attempts " + std::to_string(max_attempts) +
                       ") and each time its worker stopped renewing its lease; the last "
                       "worker was " +
                       (lease.worker.empty() ? std::string("unnamed") : lease.worker))
          .bind(2, now)
          .bind(3, lease.run_id)
          .run();
    }
    drop_staged_locked(lease.run_id);
  }
  std::sort(batches.begin(), batches.end());
  batches.erase(std::unique(batches.begin(), batches.end()), batches.end());
  for (const auto batch_id : batches) refresh_batch_locked(batch_id);
  transaction.commit();
  return expired;
}

int Store::renew_all_leases() {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  Statement update(connection_,
                   "UPDATE runs SET lease_expires_at = ? + lease_ttl_ms WHERE state = 'RUNNING' "
                   "AND lease_id IS NOT NULL");
  update.bind(1, now_ms()).run();
  const int renewed = connection_.changes();
  connection_.exec(
      "DELETE FROM staged_channels WHERE NOT EXISTS (SELECT 1 FROM runs WHERE runs.id = "
      "staged_channels.run_id AND runs.state = 'RUNNING' AND runs.lease_id = "
      "staged_channels.lease_id)");
  transaction.commit();
  return renewed;
}

std::int64_t Store::count_leased() {
  return with_reader([&](sqlite::Connection& db) {
    return db.query_int(
        "SELECT COUNT(*) FROM runs WHERE state = 'RUNNING' AND lease_id IS NOT NULL");
  });
}

std::optional<RunRecord> Store::get_run(std::int64_t run_id) {
  return with_reader([&](sqlite::Connection& db) -> std::optional<RunRecord> {
    Statement select(db, std::string("SELECT ") + kRunColumns + " FROM runs WHERE id = ?");
    select.bind(1, run_id);
    if (!select.step()) return std::nullopt;
    return read_run(select);
  });
}

namespace {

// The id bounds of a page: past the cursor in the listing's direction, below before_id.
std::string id_bounds(ListOrder order, std::int64_t past_id,
                      const std::optional<std::int64_t>& before_id) {
  std::string sql;
  if (order == ListOrder::kOldestFirst) {
    sql = "id > ?1";
  } else {
    sql = past_id > 0 ? "id < ?1" : "?1 = 0";
  }
  if (before_id) sql += " AND id < ?6";
  return sql;
}

const char* id_order(ListOrder order) {
  return order == ListOrder::kNewestFirst ? " ORDER BY id DESC" : " ORDER BY id";
}

}  // namespace

std::vector<RunRecord> Store::list_runs(const RunFilter& filter, std::int64_t past_id, int limit,
                                        ListOrder order) {
  return with_reader([&](sqlite::Connection& db) {
    std::string sql = std::string("SELECT ") + kRunColumns + " FROM runs WHERE " +
                      id_bounds(order, past_id, filter.before_id);
    if (filter.state) sql += " AND state = ?2";
    if (filter.batch_id) sql += " AND batch_id = ?3";
    if (filter.case_name) sql += " AND case_name = ?4";
    sql += id_order(order);
    sql += " LIMIT ?5";
    Statement select(db, sql);
    select.bind(1, past_id).bind(5, limit);
    if (filter.before_id) select.bind(6, *filter.before_id);
    if (filter.state) select.bind(2, to_string(*filter.state));
    if (filter.batch_id) select.bind(3, *filter.batch_id);
    if (filter.case_name) select.bind(4, *filter.case_name);
    std::vector<RunRecord> runs;
    while (select.step()) runs.push_back(read_run(select));
    return runs;
  });
}

std::optional<BatchRecord> Store::get_batch(std::int64_t batch_id) {
  return with_reader([&](sqlite::Connection& db) { return read_batch(db, batch_id); });
}

std::optional<BatchRecord> Store::get_batch_locked(std::int64_t batch_id) {
  return read_batch(connection_, batch_id);
}

namespace {

std::optional<BatchRecord> read_batch(sqlite::Connection& db, std::int64_t batch_id) {
  Statement select(db,
                   "SELECT id, kind, label, phases_json, group_count, request_json, state, "
                   "created_at, finished_at FROM batches WHERE id = ?");
  select.bind(1, batch_id);
  if (!select.step()) return std::nullopt;
  BatchRecord batch;
  batch.id = select.column_int(0);
  batch.kind = parse_batch_kind(select.column_text(1)).value_or(BatchKind::kSingle);
  batch.label = select.column_text(2);
  batch.phases_deg = phases_from_json(select.column_text(3));
  batch.group_count = static_cast<int>(select.column_int(4));
  batch.request_json = select.column_text(5);
  batch.state = parse_run_state(select.column_text(6)).value_or(RunState::kFailed);
  batch.created_at = select.column_int(7);
  batch.finished_at = select.column_optional_int(8);

  Statement members(db,
                    "SELECT id, progress FROM runs WHERE batch_id = ? "
                    "ORDER BY group_index, phase_deg, id");
  members.bind(1, batch_id);
  double progress_sum = 0.0;
  while (members.step()) {
    batch.run_ids.push_back(members.column_int(0));
    progress_sum += members.column_double(1);
  }
  const auto expected =
      static_cast<double>(batch.group_count) * static_cast<double>(batch.phases_deg.size());
  batch.progress = expected > 0 ? std::min(1.0, progress_sum / expected) : 0.0;
  return batch;
}

}  // namespace

std::vector<BatchRecord> Store::list_batches(const BatchFilter& filter, std::int64_t past_id,
                                             int limit, ListOrder order) {
  return with_reader([&](sqlite::Connection& db) {
    std::string sql =
        std::string("SELECT id FROM batches WHERE ") + id_bounds(order, past_id, filter.before_id);
    if (filter.state) sql += " AND state = ?2";
    if (filter.kind) sql += " AND kind = ?3";
    sql += id_order(order);
    sql += " LIMIT ?4";
    std::vector<std::int64_t> ids;
    {
      Statement select(db, sql);
      select.bind(1, past_id).bind(4, limit);
      if (filter.before_id) select.bind(6, *filter.before_id);
      if (filter.state) select.bind(2, to_string(*filter.state));
      if (filter.kind) select.bind(3, to_string(*filter.kind));
      while (select.step()) ids.push_back(select.column_int(0));
    }
    std::vector<BatchRecord> batches;
    for (const auto id : ids) {
      if (auto batch = read_batch(db, id)) batches.push_back(std::move(*batch));
    }
    return batches;
  });
}

std::vector<RunRecord> Store::group_runs(std::int64_t batch_id, int group_index) {
  return with_reader([&](sqlite::Connection& db) {
    Statement select(db, std::string("SELECT ") + kRunColumns +
                                      " FROM runs WHERE batch_id = ? AND group_index = ? "
                                      "ORDER BY phase_deg, id");
    select.bind(1, batch_id).bind(2, group_index);
    std::vector<RunRecord> runs;
    while (select.step()) runs.push_back(read_run(select));
    return runs;
  });
}

std::optional<std::int64_t> Store::find_reusable_run(const std::string& spec_hash,
                                                     const std::string& engine_version,
                                                     const std::string& spec_json) {
  return with_reader([&](sqlite::Connection& db) -> std::optional<std::int64_t> {
    // The hash narrows the search through the index; comparing the full canonical text as
    // well makes a hash collision harmless.
    Statement select(db,
                     "SELECT id FROM runs WHERE spec_hash = ? AND engine_version = ? AND state = "
                     "'SUCCEEDED' AND source = 'SIMULATED' AND reused_from IS NULL AND spec_json = "
                     "? ORDER BY id LIMIT 1");
    select.bind(1, spec_hash).bind(2, engine_version).bind(3, spec_json);
    if (!select.step()) return std::nullopt;
    return select.column_int(0);
  });
}

void Store::insert_channels_locked(ChannelOwner owner, const std::vector<Channel>& channels) {
  Statement insert_channel(connection_,
                           "INSERT INTO channels (owner_kind, owner_id, name, start_time, dt, "
                           "sample_count, chunk_samples, chunk_count, checksum, data_hash) "
                           "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  Statement insert_chunk(connection_,
                         "INSERT INTO channel_chunks (channel_id, chunk_index, data) "
                         "VALUES (?, ?, ?)");
  const std::int64_t chunk = options_.chunk_samples;
  for (const Channel& channel : channels) {
    const auto count = static_cast<std::int64_t>(channel.values.size());
    const std::int64_t chunk_count = (count + chunk - 1) / chunk;
    ChannelChecksum checksum;
    DataHash data_hash;
    std::vector<std::vector<std::uint8_t>> blobs;
    blobs.reserve(static_cast<std::size_t>(chunk_count));
    for (std::int64_t c = 0; c < chunk_count; ++c) {
      const std::int64_t first = c * chunk;
      const std::int64_t size = std::min(chunk, count - first);
      blobs.push_back(encode_float64_le(
          std::span<const double>(channel.values).subspan(first, static_cast<std::size_t>(size))));
      checksum.update(blobs.back());
      data_hash.update(blobs.back());
    }
    insert_channel.reset();
    insert_channel.bind(1, owner_kind_name(owner.kind))
        .bind(2, owner.id)
        .bind(3, channel.name)
        .bind(4, channel.start_time)
        .bind(5, channel.dt)
        .bind(6, count)
        .bind(7, chunk)
        .bind(8, chunk_count)
        .bind(9, checksum.hex())
        .bind(10, data_hash.hex())
        .run();
    const std::int64_t channel_id = connection_.last_insert_rowid();
    for (std::int64_t c = 0; c < chunk_count; ++c) {
      insert_chunk.reset();
      insert_chunk.bind(1, channel_id).bind(2, c).bind_blob(3, blobs[c]).run();
    }
  }
  if (options_.on_channels_written) options_.on_channels_written();
}

std::int64_t Store::file_bytes() const {
  std::int64_t total = 0;
  for (const auto& file : {path_, std::filesystem::path(path_.string() + "-wal")}) {
    std::error_code error;
    const auto size = std::filesystem::file_size(file, error);
    if (!error) total += static_cast<std::int64_t>(size);
  }
  return total;
}

int Store::auto_vacuum_mode() {
  std::lock_guard lock(mutex_);
  return static_cast<int>(connection_.query_int("PRAGMA auto_vacuum"));
}

namespace {

// The runs of a batch and what holds it back from deletion by itself (not counting reuse).
std::optional<std::string> active_reason(sqlite::Connection& db, std::int64_t batch_id) {
  {
    Statement exists(db, "SELECT 1 FROM batches WHERE id = ?");
    exists.bind(1, batch_id);
    if (!exists.step()) return "no batch with that id";
  }
  {
    Statement active(db,
                     "SELECT id, state FROM runs WHERE batch_id = ? AND state IN ('QUEUED', "
                     "'RUNNING') ORDER BY id LIMIT 1");
    active.bind(1, batch_id);
    if (active.step()) {
      return "run " + std::to_string(active.column_int(0)) + " is " + active.column_text(1) +
             " (cancel it first)";
    }
  }
  {
    Statement pending(db,
                      "SELECT group_index FROM decompositions WHERE batch_id = ? AND state = "
                      "'PENDING' LIMIT 1");
    pending.bind(1, batch_id);
    if (pending.step()) {
      return "the decomposition of group " + std::to_string(pending.column_int(0)) +
             " is being computed";
    }
  }
  // A complete group without a decomposition is about to get one (the core computes it
  // as soon as the last member SUCCEEDED).
  Statement complete(db,
                     "SELECT r.group_index FROM runs r JOIN batches b ON b.id = r.batch_id "
                     "WHERE r.batch_id = ?1 AND b.kind <> 'single' AND r.state = 'SUCCEEDED' "
                     "AND NOT EXISTS (SELECT 1 FROM decompositions d WHERE d.batch_id = ?1 AND "
                     "d.group_index = r.group_index) GROUP BY r.group_index "
                     "HAVING COUNT(*) = json_array_length(MAX(b.phases_json)) LIMIT 1");
  complete.bind(1, batch_id);
  if (complete.step()) {
    return "group " + std::to_string(complete.column_int(0)) +
           " is complete and its decomposition is about to be computed";
  }
  return std::nullopt;
}

// Channels owned by the runs and decompositions of batch ?1.
constexpr const char* kBatchChannels =
    "SELECT id FROM channels WHERE (owner_kind = 'run' AND owner_id IN (SELECT id FROM runs "
    "WHERE batch_id = ?1)) OR (owner_kind = 'decomposition' AND owner_id IN (SELECT id FROM "
    "decompositions WHERE batch_id = ?1))";

}  // namespace

DeletionReport Store::delete_batches(const std::vector<std::int64_t>& batch_ids, bool dry_run,
                                     bool all_or_nothing) {
  DeletionReport report;
  report.dry_run = dry_run;
  std::lock_guard lock(mutex_);
  report.file_bytes_before = file_bytes();
  {
    Transaction transaction(connection_);
    const std::set<std::int64_t> wanted(batch_ids.begin(), batch_ids.end());
    std::map<std::int64_t, std::string> kept;
    for (const auto id : wanted) {
      if (auto reason = active_reason(connection_, id)) kept[id] = *reason;
    }
    // Reuse across batches: (reusing run, its batch, reused run, that run's batch).
    struct Reuse {
      std::int64_t run, batch, original, original_batch;
    };
    std::vector<Reuse> reuses;
    {
      Statement select(connection_,
                       "SELECT r.id, r.batch_id, o.id, o.batch_id FROM runs r JOIN runs o ON o.id "
                       "= r.reused_from WHERE r.batch_id <> o.batch_id");
      while (select.step()) {
        reuses.push_back({select.column_int(0), select.column_int(1), select.column_int(2),
                          select.column_int(3)});
      }
    }
    // A batch whose result a kept batch reuses is kept; keeping it may keep others.
    const auto going = [&](std::int64_t id) { return wanted.count(id) && !kept.count(id); };
    for (bool changed = true; changed;) {
      changed = false;
      for (const auto& reuse : reuses) {
        if (going(reuse.original_batch) && !going(reuse.batch)) {
          kept[reuse.original_batch] =
              "run " + std::to_string(reuse.run) + " of batch " + std::to_string(reuse.batch) +
              " (kept) reuses the result of its run " + std::to_string(reuse.original) +
              "; delete that batch too, or first";
          changed = true;
        }
      }
    }
    for (const auto& [id, reason] : kept) report.kept.push_back({id, reason});
    if (all_or_nothing && !kept.empty()) {
      report.file_bytes_after = report.file_bytes_before;
      return report;  // rolls back; nothing is deleted
    }
    for (const auto id : wanted) {
      if (!going(id)) continue;
      report.batch_ids.push_back(id);
      {
        Statement runs(connection_, "SELECT id FROM runs WHERE batch_id = ? ORDER BY id");
        runs.bind(1, id);
        while (runs.step()) report.run_ids.push_back(runs.column_int(0));
      }
      {
        Statement count(connection_, "SELECT COUNT(*) FROM decompositions WHERE batch_id = ?");
        count.bind(1, id);
        count.step();
        report.decompositions += static_cast<int>(count.column_int(0));
      }
      {
        Statement bytes(connection_,
                        std::string("SELECT COALESCE(SUM(length(data)), 0) FROM channel_chunks "
                                    "WHERE channel_id IN (") +
                            kBatchChannels + ")");
        bytes.bind(1, id);
        bytes.step();
        report.sample_bytes += bytes.column_int(0);
      }
      {
        Statement bytes(connection_,
                        "SELECT COALESCE(SUM(length(data)), 0) FROM staged_channels WHERE run_id IN "
                        "(SELECT id FROM runs WHERE batch_id = ?)");
        bytes.bind(1, id);
        bytes.step();
        report.sample_bytes += bytes.column_int(0);
      }
    }
    if (dry_run) {
      report.file_bytes_after = report.file_bytes_before;
      return report;  // the transaction rolls back: nothing was written
    }
    // A deleted run may reuse another deleted batch's run: the references are checked at
    // the commit, when both are gone (the setting ends with the transaction).
    connection_.exec("PRAGMA defer_foreign_keys=ON");
    for (const auto id : report.batch_ids) {
      for (const std::string& sql :
           {std::string("DELETE FROM channel_chunks WHERE channel_id IN (") + kBatchChannels + ")",
            std::string("DELETE FROM channels WHERE id IN (") + kBatchChannels + ")",
            std::string("DELETE FROM summaries WHERE decomposition_id IN (SELECT id FROM "
                        "decompositions WHERE batch_id = ?1)"),
            std::string("DELETE FROM decompositions WHERE batch_id = ?1"),
            std::string("DELETE FROM staged_channels WHERE run_id IN (SELECT id FROM runs WHERE "
                        "batch_id = ?1)"),
            std::string("DELETE FROM runs WHERE batch_id = ?1"),
            std::string("DELETE FROM batches WHERE id = ?1")}) {
        Statement statement(connection_, sql);
        statement.bind(1, id);
        statement.step();
      }
    }
    if (options_.on_batches_deleted) options_.on_batches_deleted();
    transaction.commit();
  }
  if (!report.batch_ids.empty()) {
    // Freed pages go back to the file system when the file has incremental vacuum (a no-op
    // otherwise: they are reused by later writes); the checkpoint folds the log back into the
    // file and truncates it.
    connection_.exec("PRAGMA incremental_vacuum");
    connection_.exec("PRAGMA wal_checkpoint(TRUNCATE)");
  }
  report.file_bytes_after = file_bytes();
  return report;
}

std::vector<std::int64_t> Store::prunable_batches(const PruneFilter& filter) {
  return with_reader([&](sqlite::Connection& db) {
    std::string sql =
        "SELECT id FROM batches WHERE state IN ('SUCCEEDED', 'FAILED', 'CANCELLED')";
    if (filter.created_before) sql += " AND created_at < " + std::to_string(*filter.created_before);
    if (!filter.states.empty()) {
      sql += " AND state IN (";
      for (std::size_t i = 0; i < filter.states.size(); ++i) {
        sql += std::string(i ? ", '" : "'") + std::string(to_string(filter.states[i])) + "'";
      }
      sql += ")";
    }
    if (!filter.batch_ids.empty()) {
      sql += " AND id IN (";
      for (std::size_t i = 0; i < filter.batch_ids.size(); ++i) {
        sql += (i ? ", " : "") + std::to_string(filter.batch_ids[i]);
      }
      sql += ")";
    }
    sql += " ORDER BY id";
    Statement select(db, sql);
    std::vector<std::int64_t> ids;
    while (select.step()) ids.push_back(select.column_int(0));
    return ids;
  });
}

std::vector<ChannelInfo> Store::list_channels(ChannelOwner owner) {
  return with_reader([&](sqlite::Connection& db) {
    Statement select(db, std::string("SELECT ") + kChannelColumns +
                                      " FROM channels WHERE owner_kind = ? AND owner_id = ? "
                                      "ORDER BY id");
    select.bind(1, owner_kind_name(owner.kind)).bind(2, owner.id);
    std::vector<ChannelInfo> infos;
    while (select.step()) infos.push_back(read_channel_info(select));
    return infos;
  });
}

std::optional<ChannelInfo> Store::find_channel(ChannelOwner owner, const std::string& name) {
  return with_reader([&](sqlite::Connection& db) -> std::optional<ChannelInfo> {
    Statement select(db, std::string("SELECT ") + kChannelColumns +
                                      " FROM channels WHERE owner_kind = ? AND owner_id = ? AND "
                                      "name = ?");
    select.bind(1, owner_kind_name(owner.kind)).bind(2, owner.id).bind(3, name);
    if (!select.step()) return std::nullopt;
    return read_channel_info(select);
  });
}

std::optional<Channel> Store::read_channel(ChannelOwner owner, const std::string& name) {
  return with_reader([&](sqlite::Connection& db) -> std::optional<Channel> {
    Statement select(db, std::string("SELECT ") + kChannelColumns +
                             " FROM channels WHERE owner_kind = ? AND owner_id = ? AND name = ?");
    select.bind(1, owner_kind_name(owner.kind)).bind(2, owner.id).bind(3, name);
    if (!select.step()) return std::nullopt;
    const ChannelInfo info = read_channel_info(select);
    // Verified with the fast hash when the channel has one (written since schema version
    // 3), else with its FNV-1a checksum.
    const std::optional<std::string> stored_hash = select.column_optional_text(8);
    const auto corrupt = [&](const std::string& what) {
      return std::runtime_error("channel '" + name + "' (id " + std::to_string(info.id) +
                                ") is corrupt: " + what);
    };
    Channel channel{info.name, info.start_time, info.dt, {}};
    // The samples go from the database pages straight into the channel's vector (one copy):
    // its bytes are the stored little-endian float64s on a little-endian host.
    channel.values.resize(static_cast<std::size_t>(info.sample_count));
    const std::span<std::uint8_t> bytes(reinterpret_cast<std::uint8_t*>(channel.values.data()),
                                        channel.values.size() * sizeof(double));
    Statement chunks(db,
                     "SELECT rowid, chunk_index FROM channel_chunks WHERE channel_id = ? ORDER BY "
                     "chunk_index");
    chunks.bind(1, info.id);
    ChannelChecksum checksum;
    DataHash data_hash;
    std::int64_t expected_index = 0;
    std::size_t filled = 0;
    {
      sqlite::BlobReader blob(db, "channel_chunks", "data");
      while (chunks.step()) {
        if (chunks.column_int(1) != expected_index++) {
          throw std::runtime_error("channel '" + name + "' (id " + std::to_string(info.id) +
                                   ") is missing chunk " + std::to_string(expected_index - 1));
        }
        const auto size = static_cast<std::size_t>(blob.open(chunks.column_int(0)));
        if (size % 8 != 0 || size > bytes.size() - filled) {
          throw corrupt("chunk " + std::to_string(expected_index - 1) + " has " +
                        std::to_string(size) + " bytes, " +
                        std::to_string(bytes.size() - filled) + " expected at most");
        }
        const auto part = bytes.subspan(filled, size);
        blob.read(part, 0);
        if (stored_hash) {
          data_hash.update(part);
        } else {
          checksum.update(part);
        }
        filled += size;
      }
    }
    const std::string found = stored_hash ? data_hash.hex() : checksum.hex();
    const std::string& expected = stored_hash ? *stored_hash : info.checksum;
    if (filled != bytes.size() || found != expected) {
      throw corrupt(std::to_string(filled / 8) + " samples with " +
                    (stored_hash ? "data hash " : "checksum ") + found + ", stored " +
                    std::to_string(info.sample_count) + " with " + expected);
    }
    to_host_order(channel.values);
    return channel;
  });
}

std::vector<double> Store::read_samples(std::int64_t channel_id, std::int64_t first,
                                        std::int64_t count) {
  return with_reader([&](sqlite::Connection& db) {
    Statement info(db, "SELECT sample_count, chunk_samples FROM channels WHERE id = ?");
    info.bind(1, channel_id);
    if (!info.step()) {
      throw std::runtime_error("no stored channel with id " + std::to_string(channel_id));
    }
    const std::int64_t total = info.column_int(0);
    const std::int64_t chunk = info.column_int(1);
    const std::int64_t from = std::clamp<std::int64_t>(first, 0, total);
    const std::int64_t end =
        std::clamp<std::int64_t>(from + std::max<std::int64_t>(count, 0), from, total);
    std::vector<double> out(static_cast<std::size_t>(end - from));
    if (out.empty()) return out;
    const std::span<std::uint8_t> bytes(reinterpret_cast<std::uint8_t*>(out.data()),
                                        out.size() * sizeof(double));
    Statement chunks(db,
                     "SELECT rowid, chunk_index FROM channel_chunks WHERE channel_id = ? AND "
                     "chunk_index BETWEEN ? AND ? ORDER BY chunk_index");
    chunks.bind(1, channel_id).bind(2, from / chunk).bind(3, (end - 1) / chunk);
    std::int64_t filled = 0;  // samples
    {
      sqlite::BlobReader blob(db, "channel_chunks", "data");
      while (chunks.step()) {
        // Only the part of each chunk inside the window is read.
        const std::int64_t chunk_first = chunks.column_int(1) * chunk;
        const std::int64_t chunk_size = blob.open(chunks.column_int(0)) / 8;
        const std::int64_t lo = std::max(from, chunk_first);
        const std::int64_t hi = std::min(end, chunk_first + chunk_size);
        if (lo != from + filled) break;  // a missing chunk: reported below
        if (hi <= lo) continue;
        blob.read(bytes.subspan(static_cast<std::size_t>(filled) * 8,
                                static_cast<std::size_t>(hi - lo) * 8),
                  (lo - chunk_first) * 8);
        filled += hi - lo;
      }
    }
    if (filled != end - from) {
      throw std::runtime_error("channel id " + std::to_string(channel_id) + " is missing chunks");
    }
    to_host_order(out);
    return out;
  });
}

bool Store::claim_decomposition(std::int64_t batch_id, int group_index,
                                const std::vector<std::int64_t>& run_ids,
                                const std::vector<double>& phases_deg) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  Statement insert(connection_,
                   "INSERT OR IGNORE INTO decompositions (batch_id, group_index, state, "
                   "run_ids_json, phases_json, created_at) VALUES (?, ?, 'PENDING', ?, ?, ?)");
  insert.bind(1, batch_id)
      .bind(2, group_index)
      .bind(3, nlohmann::json(run_ids).dump())
      .bind(4, phases_to_json(phases_deg))
      .bind(5, now_ms())
      .run();
  const bool claimed = connection_.changes() == 1;
  if (claimed) refresh_batch_locked(batch_id);
  transaction.commit();
  return claimed;
}

void Store::complete_decomposition(std::int64_t batch_id, int group_index,
                                   const std::vector<Channel>& parts,
                                   const std::string& summary_json,
                                   const std::string& analyzer_version) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  Statement select(connection_,
                   "SELECT id FROM decompositions WHERE batch_id = ? AND group_index = ? AND "
                   "state = 'PENDING'");
  select.bind(1, batch_id).bind(2, group_index);
  if (!select.step()) {
    throw std::runtime_error("no pending decomposition for batch " + std::to_string(batch_id) +
                             " group " + std::to_string(group_index));
  }
  const std::int64_t id = select.column_int(0);
  Statement update(connection_,
                   "UPDATE decompositions SET state = 'SUCCEEDED', analyzer_version = ?, "
                   "finished_at = ? WHERE id = ?");
  update.bind(1, analyzer_version).bind(2, now_ms()).bind(3, id).run();
  Statement summary(connection_,
                    "INSERT INTO summaries (decomposition_id, summary_json) VALUES (?, ?)");
  summary.bind(1, id).bind(2, summary_json).run();
  insert_channels_locked({ChannelOwnerKind::kDecomposition, id}, parts);
  refresh_batch_locked(batch_id);
  transaction.commit();
}

void Store::fail_decomposition(std::int64_t batch_id, int group_index, const std::string& error) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  Statement update(connection_,
                   "UPDATE decompositions SET state = 'FAILED', error = ?, finished_at = ? "
                   "WHERE batch_id = ? AND group_index = ? AND state = 'PENDING'");
  update.bind(1, error).bind(2, now_ms()).bind(3, batch_id).bind(4, group_index).run();
  refresh_batch_locked(batch_id);
  transaction.commit();
}

int Store::discard_pending_decompositions() {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  connection_.exec("DELETE FROM decompositions WHERE state = 'PENDING'");
  const int count = connection_.changes();
  transaction.commit();
  return count;
}

std::optional<DecompositionRecord> Store::get_decomposition(std::int64_t batch_id,
                                                            int group_index) {
  return with_reader([&](sqlite::Connection& db) -> std::optional<DecompositionRecord> {
    Statement select(db, std::string(kDecompositionSelect) +
                                      "WHERE d.batch_id = ? AND d.group_index = ?");
    select.bind(1, batch_id).bind(2, group_index);
    if (!select.step()) return std::nullopt;
    return read_decomposition(select);
  });
}

std::vector<DecompositionRecord> Store::list_decompositions(std::int64_t batch_id) {
  return with_reader([&](sqlite::Connection& db) {
    Statement select(db, std::string(kDecompositionSelect) +
                                      "WHERE d.batch_id = ? ORDER BY d.group_index");
    select.bind(1, batch_id);
    std::vector<DecompositionRecord> records;
    while (select.step()) records.push_back(read_decomposition(select));
    return records;
  });
}

std::optional<std::int64_t> Store::batch_of_run_locked(std::int64_t run_id) {
  Statement select(connection_, "SELECT batch_id FROM runs WHERE id = ?");
  select.bind(1, run_id);
  if (!select.step()) return std::nullopt;
  return select.column_int(0);
}

void Store::refresh_batch_locked(std::int64_t batch_id) {
  // A batch's state follows its members: QUEUED until any member starts or ends, RUNNING
  // while members are active or missing (an upload still to come) or a pair's
  // decomposition is pending, then FAILED if any member or decomposition failed, CANCELLED
  // if any was cancelled, SUCCEEDED otherwise.
  Statement batch(connection_, "SELECT kind, phases_json, group_count FROM batches WHERE id = ?");
  batch.bind(1, batch_id);
  if (!batch.step()) return;
  const BatchKind kind = parse_batch_kind(batch.column_text(0)).value_or(BatchKind::kSingle);
  const std::int64_t groups = batch.column_int(2);
  const auto expected =
      static_cast<std::int64_t>(phases_from_json(batch.column_text(1)).size()) * groups;

  std::map<std::string, std::int64_t> runs;
  {
    Statement counts(connection_,
                     "SELECT state, COUNT(*) FROM runs WHERE batch_id = ? GROUP BY state");
    counts.bind(1, batch_id);
    while (counts.step()) runs[counts.column_text(0)] = counts.column_int(1);
  }
  std::map<std::string, std::int64_t> decompositions;
  {
    Statement counts(connection_,
                     "SELECT state, COUNT(*) FROM decompositions WHERE batch_id = ? GROUP BY "
                     "state");
    counts.bind(1, batch_id);
    while (counts.step()) decompositions[counts.column_text(0)] = counts.column_int(1);
  }
  const std::int64_t active = runs["QUEUED"] + runs["RUNNING"];
  const std::int64_t terminal = runs["SUCCEEDED"] + runs["FAILED"] + runs["CANCELLED"];
  std::string state;
  if (active > 0 || terminal < expected) {
    state = (runs["RUNNING"] > 0 || terminal > 0) ? "RUNNING" : "QUEUED";
  } else if (runs["FAILED"] > 0 || decompositions["FAILED"] > 0) {
    state = "FAILED";
  } else if (runs["CANCELLED"] > 0) {
    state = "CANCELLED";
  } else if (needs_decomposition(kind) && decompositions["SUCCEEDED"] < groups) {
    state = "RUNNING";
  } else {
    state = "SUCCEEDED";
  }
  const bool done = state == "SUCCEEDED" || state == "FAILED" || state == "CANCELLED";
  Statement update(connection_,
                   "UPDATE batches SET state = ?, finished_at = CASE WHEN ? THEN "
                   "COALESCE(finished_at, ?) ELSE NULL END WHERE id = ?");
  update.bind(1, state).bind(2, done ? 1 : 0).bind(3, now_ms()).bind(4, batch_id).run();
}

}  // namespace basintwin::server
