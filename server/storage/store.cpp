// Opening the store (pragmas, migrations, the read pool), transactions and snapshots, and what the
// file says of itself.
#include "server/storage/store.hpp"

#include "server/storage/schema.hpp"
#include "server/storage/store_rows.hpp"

namespace basintwin::server {

using namespace store_rows;

Store::Store(const std::filesystem::path& data_dir, StoreOptions options)
    : path_(data_dir / kDatabaseFileName), options_(std::move(options)), connection_(path_) {
  if (options_.chunk_samples < 1) {
    throw std::invalid_argument(
        "StoreOptions.chunk_samples = " + std::to_string(options_.chunk_samples) + " must be >= 1");
  }
  if (options_.read_connections < 0 || options_.read_connections > kMaxReadConnections) {
    throw std::invalid_argument(
        "StoreOptions.read_connections = " + std::to_string(options_.read_connections) +
        " must be in [0, " + std::to_string(kMaxReadConnections) + "]");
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

}  // namespace basintwin::server
