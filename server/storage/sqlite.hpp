// Small RAII wrappers over the sqlite3 C API: a connection, a prepared statement and a
// transaction. Nothing here knows BasinTwin's schema (see store.hpp for that).
//
// None of these objects is thread-safe on its own: the Store gives each connection to one
// thread at a time (its writer behind a mutex, its readers through a pool; store.hpp).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

struct sqlite3;
struct sqlite3_stmt;
struct sqlite3_blob;

namespace basintwin::server::sqlite {

// A failed sqlite3 call: the SQLite result code and its message (with the SQL or the
// operation that failed).
class Error : public std::runtime_error {
 public:
  Error(int code, const std::string& message);
  int code() const { return code_; }

 private:
  int code_;
};

// One open database connection (sqlite3_open_v2); closed on destruction.
class Connection {
 public:
  // kReadWrite creates the file if needed; kReadOnly opens an existing file for reading only
  // (SQLITE_OPEN_READONLY: any write through it fails with SQLITE_READONLY).
  enum class Access { kReadWrite, kReadOnly };
  explicit Connection(const std::filesystem::path& path, Access access = Access::kReadWrite);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Runs one or more SQL statements that return no rows of interest.
  void exec(std::string_view sql);
  // Runs a statement returning one text value (a PRAGMA, for example).
  std::string query_text(std::string_view sql);
  std::int64_t query_int(std::string_view sql);
  // Rows changed by the most recent INSERT, UPDATE or DELETE.
  int changes() const;
  std::int64_t last_insert_rowid() const;

  sqlite3* handle() const { return db_; }

 private:
  sqlite3* db_ = nullptr;
};

// A prepared statement. Bind with 1-based indices, step() until it returns false, read
// columns with 0-based indices while a row is current.
class Statement {
 public:
  Statement(Connection& connection, std::string_view sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int index, std::int64_t value);
  Statement& bind(int index, int value) { return bind(index, static_cast<std::int64_t>(value)); }
  Statement& bind(int index, double value);
  Statement& bind(int index, std::string_view text);
  Statement& bind(int index, const char* text) { return bind(index, std::string_view(text)); }
  Statement& bind(int index, const std::string& text) {
    return bind(index, std::string_view(text));
  }
  Statement& bind_blob(int index, std::span<const std::uint8_t> bytes);
  // The same without SQLite's copy of the bytes: they must stay unchanged and alive until the
  // parameter is bound again or the statement is destroyed.
  Statement& bind_blob_static(int index, std::span<const std::uint8_t> bytes);
  Statement& bind_null(int index);
  template <typename T>
  Statement& bind(int index, const std::optional<T>& value) {
    return value ? bind(index, *value) : bind_null(index);
  }

  // Advances to the next row: true while a row is available, false when done.
  bool step();
  // Steps a statement expected to return no row (INSERT, UPDATE, DELETE).
  void run();
  void reset();

  bool is_null(int column) const;
  std::int64_t column_int(int column) const;
  double column_double(int column) const;
  std::string column_text(int column) const;
  std::optional<std::string> column_optional_text(int column) const;
  std::optional<std::int64_t> column_optional_int(int column) const;
  std::optional<double> column_optional_double(int column) const;
  std::span<const std::uint8_t> column_blob(int column) const;

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string sql_;
};

// Incremental read of one BLOB value (sqlite3_blob_open, read-only): copies bytes from the
// database pages straight into the caller's buffer, without the intermediate copy that
// sqlite3_column_blob makes of a BLOB spilling over several pages. Must be closed (destroyed)
// before the transaction it reads in ends.
class BlobReader {
 public:
  BlobReader(Connection& connection, const char* table, const char* column);
  ~BlobReader();
  BlobReader(const BlobReader&) = delete;
  BlobReader& operator=(const BlobReader&) = delete;

  // Points the reader at the value in row `rowid` and returns its size in bytes.
  std::int64_t open(std::int64_t rowid);
  // Copies out.size() bytes starting at byte `offset` of the current value.
  void read(std::span<std::uint8_t> out, std::int64_t offset);

 private:
  sqlite3* db_;
  std::string table_;
  std::string column_;
  sqlite3_blob* blob_ = nullptr;
};

// BEGIN IMMEDIATE (writers: takes the write lock up front, so a transaction never fails
// half-way with SQLITE_BUSY on lock upgrade) or BEGIN DEFERRED (readers: a consistent
// snapshot). Rolled back on destruction unless commit() was called.
class Transaction {
 public:
  enum class Mode { kDeferred, kImmediate };
  explicit Transaction(Connection& connection, Mode mode = Mode::kImmediate);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  Connection& connection_;
  bool open_ = true;
};

}  // namespace basintwin::server::sqlite
