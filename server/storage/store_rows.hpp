// The store's private parts, shared by its files (store*.cpp): row readers, column lists,
// the data hash, lease ids, and the snapshot reader. Not for use outside server/storage.
#pragma once

#include <xxhash.h>
#include <algorithm>
#include <bit>
#include <cstdio>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <stdexcept>

#include "server/storage/store.hpp"

namespace basintwin::server {

namespace store_rows {

using sqlite::Statement;
using sqlite::Transaction;

inline constexpr const char* kRunColumns =
    "id, batch_id, group_index, case_name, phase_deg, source, spec_json, spec_hash, "
    "engine_version, state, progress, error, created_at, started_at, finished_at, reused_from, "
    "attempts, lease_id, lease_worker, lease_expires_at, executor_job, version";

// Appended to an UPDATE of one run: the statement returns the row as it left it. Every UPDATE
// of runs also sets "version = version + 1" (RunRecord::version).
inline const std::string kReturningRun = std::string(" RETURNING ") + kRunColumns;

inline RunRecord read_run(const Statement& row) {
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
  run.version = row.column_int(21);
  return run;
}

// Steps an UPDATE ... RETURNING of one run (kReturningRun) to its end: the updated run, or
// nullopt when the statement matched no row.
inline std::optional<RunRecord> step_returning_run(Statement& update) {
  std::optional<RunRecord> run;
  while (update.step()) run = read_run(update);
  return run;
}

inline std::string_view owner_kind_name(ChannelOwnerKind kind) {
  return kind == ChannelOwnerKind::kRun ? "run" : "decomposition";
}

inline std::string phases_to_json(const std::vector<double>& phases) {
  return nlohmann::json(phases).dump();
}

inline std::vector<double> phases_from_json(const std::string& text) {
  return nlohmann::json::parse(text).get<std::vector<double>>();
}

inline ChannelInfo read_channel_info(const Statement& row) {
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
inline constexpr int kReaderCacheKiB = 16384;

inline constexpr const char* kChannelColumns =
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

inline DecompositionRecord read_decomposition(const Statement& row) {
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

inline constexpr const char* kDecompositionSelect =
    "SELECT d.id, d.batch_id, d.group_index, d.state, d.run_ids_json, d.phases_json, "
    "d.analyzer_version, d.error, d.created_at, d.finished_at, s.summary_json "
    "FROM decompositions d LEFT JOIN summaries s ON s.decomposition_id = d.id ";

// Stored samples are little-endian float64; read as raw bytes into doubles they need a
// byte swap only on a big-endian host.
inline void to_host_order(std::vector<double>& values) {
  if constexpr (std::endian::native == std::endian::big) {
    for (double& value : values) {
      value = std::bit_cast<double>(__builtin_bswap64(std::bit_cast<std::uint64_t>(value)));
    }
  }
}

// A batch record from its row and its members' (defined with the batch reads below).
std::optional<BatchRecord> read_batch(sqlite::Connection& db, std::int64_t batch_id);

// 128 random bits in hex: a lease id nobody can guess or reuse by accident.
inline std::string new_lease_id() {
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

inline std::string short_lease(const std::string& lease_id) {
  return lease_id.size() > 8 ? lease_id.substr(0, 8) : lease_id;
}

// The id bounds of a page: past the cursor in the listing's direction, below before_id.
inline std::string id_bounds(ListOrder order, std::int64_t past_id,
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

inline const char* id_order(ListOrder order) {
  return order == ListOrder::kNewestFirst ? " ORDER BY id DESC" : " ORDER BY id";
}

}  // namespace store_rows

template <typename Read>
auto Store::with_reader(Read&& read) {
  // Every read call is one snapshot (BEGIN DEFERRED): a call that runs several statements
  // (a batch and its members, a channel and its chunks) never mixes two commits.
  const auto in_snapshot = [&](sqlite::Connection& db) {
    sqlite::Transaction snapshot(db, sqlite::Transaction::Mode::kDeferred);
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

}  // namespace basintwin::server
