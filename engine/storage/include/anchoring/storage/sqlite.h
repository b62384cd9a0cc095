// Thin RAII over the SQLite C API, for the modules that keep tables in the
// daemon's database (history, affordance): a connection, a prepared
// statement, and the one translation of SQLite result codes.
#ifndef ANCHORING_STORAGE_SQLITE_H_
#define ANCHORING_STORAGE_SQLITE_H_

#include <sqlite3.h>

#include <cstdint>
#include <string>
#include <string_view>

#include "anchoring/core/status.h"

namespace anchoring::storage {

/// SQLITE_BUSY/LOCKED -> kUnavailable, CORRUPT/NOTADB -> kDataLoss,
/// CONSTRAINT -> kFailedPrecondition, CANTOPEN/PERM/READONLY -> kUnavailable,
/// else kInternal. `what` says what was being done.
Status SqliteError(int code, sqlite3* db, std::string_view what);

class Database {
 public:
  Database() = default;
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  Status Open(const std::string& path, bool read_only);
  /// Runs one or more statements without results.
  Status Exec(std::string_view sql, std::string_view what);
  sqlite3* get() const { return db_; }

 private:
  sqlite3* db_ = nullptr;
};

class Statement {
 public:
  Statement() = default;
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Status Prepare(const Database& db, std::string_view sql);
  /// Binds by 1-based position.
  void Bind(int i, std::int64_t v) { sqlite3_bind_int64(stmt_, i, v); }
  void Bind(int i, double v) { sqlite3_bind_double(stmt_, i, v); }
  void Bind(int i, std::string_view v) {
    sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  }
  void BindNull(int i) { sqlite3_bind_null(stmt_, i); }
  /// SQLITE_ROW -> true, SQLITE_DONE -> false; anything else sets *status.
  bool Step(Status* status);
  /// Runs to completion (for INSERT/UPDATE), then resets.
  Status Run();
  void Reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  std::int64_t Int(int col) const { return sqlite3_column_int64(stmt_, col); }
  double Real(int col) const { return sqlite3_column_double(stmt_, col); }
  std::string Text(int col) const {
    const unsigned char* t = sqlite3_column_text(stmt_, col);
    return t ? std::string(reinterpret_cast<const char*>(t), sqlite3_column_bytes(stmt_, col)) : std::string();
  }
  bool IsNull(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }

 private:
  sqlite3* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
};

}  // namespace anchoring::storage

#endif  // ANCHORING_STORAGE_SQLITE_H_
