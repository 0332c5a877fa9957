#pragma once
// Internal: the small SQLite layer shared by the daemon's stores (the run store,
// the block registry): prepared statements that finalise themselves and map
// NaN to NULL, transactions rolled back unless committed, one-value queries,
// and the connection settings (WAL, synchronous=FULL, foreign keys, busy
// timeout) both stores rely on for durability.
#include <fcntl.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>

#include "standcal/checks/position_checks.hpp"
#include "standcal/common/result.hpp"

namespace standcal::store::sql {

inline Error SqlError(sqlite3* db, const std::string& what) {
  return MakeError(Error::Code::kIo, what + ": " + (db ? sqlite3_errmsg(db) : "cannot allocate SQLite handle"));
}

// A prepared statement that finalises itself. Binding NaN stores NULL (SQLite
// has no NaN), and reading NULL as a double gives NaN back.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) { rc_ = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr); }
  ~Stmt() { sqlite3_finalize(stmt_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  bool ok() const { return rc_ == SQLITE_OK; }
  Stmt& Bind(int i, double v) {
    if (rc_ != SQLITE_OK) return *this;
    rc_ = std::isnan(v) ? sqlite3_bind_null(stmt_, i) : sqlite3_bind_double(stmt_, i, v);
    return *this;
  }
  Stmt& Bind(int i, int64_t v) {
    if (rc_ == SQLITE_OK) rc_ = sqlite3_bind_int64(stmt_, i, v);
    return *this;
  }
  Stmt& Bind(int i, int v) { return Bind(i, static_cast<int64_t>(v)); }
  Stmt& Bind(int i, const std::string& v) {
    if (rc_ == SQLITE_OK) rc_ = sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& Bind(int i, const char* v) { return Bind(i, std::string(v)); }
  // SQLITE_ROW, SQLITE_DONE, or an error code (sticky after bind errors).
  int Step() {
    if (rc_ != SQLITE_OK && rc_ != SQLITE_ROW && rc_ != SQLITE_DONE) return rc_;
    rc_ = sqlite3_step(stmt_);
    return rc_;
  }
  Status Run(const std::string& what) {
    int rc = Step();
    if (rc != SQLITE_DONE && rc != SQLITE_ROW) return SqlError(db_, what);
    return OkStatus();
  }
  void Reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
    rc_ = SQLITE_OK;
  }
  double Double(int c) const {
    return sqlite3_column_type(stmt_, c) == SQLITE_NULL ? checks::kNaN : sqlite3_column_double(stmt_, c);
  }
  int64_t Int(int c) const { return sqlite3_column_int64(stmt_, c); }
  std::string Text(int c) const {
    const auto* p = sqlite3_column_text(stmt_, c);
    return p ? std::string(reinterpret_cast<const char*>(p), sqlite3_column_bytes(stmt_, c)) : "";
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  int rc_;
};

inline Status Exec(sqlite3* db, const char* sql, const std::string& what) {
  char* msg = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &msg) != SQLITE_OK) {
    std::string m = msg ? msg : sqlite3_errmsg(db);
    sqlite3_free(msg);
    return MakeError(Error::Code::kIo, what + ": " + m);
  }
  return OkStatus();
}

// A transaction rolled back unless committed: an error half-way through a
// position leaves nothing of it behind.
class Transaction {
 public:
  explicit Transaction(sqlite3* db) : db_(db) {}
  Status Begin() {
    // IMMEDIATE takes the write lock now, so a concurrent reader's lock shows up
    // here (honouring busy_timeout) rather than half-way through the inserts.
    Status s = Exec(db_, "BEGIN IMMEDIATE", "begin transaction");
    active_ = s.ok();
    return s;
  }
  // A read transaction (deferred, works on a read-only connection): several
  // SELECTs see one snapshot, even while another process commits.
  Status BeginRead() {
    Status s = Exec(db_, "BEGIN", "begin read transaction");
    active_ = s.ok();
    return s;
  }
  Status Commit() {
    Status s = Exec(db_, "COMMIT", "commit");
    if (s) active_ = false;
    return s;
  }
  ~Transaction() {
    if (active_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }

 private:
  sqlite3* db_;
  bool active_ = false;
};

inline Result<std::string> QueryText(sqlite3* db, const char* sql, const std::string& what) {
  Stmt s(db, sql);
  if (!s.ok()) return SqlError(db, what);
  int rc = s.Step();
  if (rc == SQLITE_ROW) return s.Text(0);
  if (rc == SQLITE_DONE) return std::string();
  return SqlError(db, what);
}

inline Result<int64_t> QueryInt(sqlite3* db, const char* sql, const std::string& what) {
  Stmt s(db, sql);
  if (!s.ok()) return SqlError(db, what);
  int rc = s.Step();
  if (rc == SQLITE_ROW) return s.Int(0);
  if (rc == SQLITE_DONE) return int64_t{0};
  return SqlError(db, what);
}

// Makes the directory entries of a new file/directory durable.
inline void SyncDirectory(const std::filesystem::path& dir) {
  int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

inline Status ApplyConnectionPragmas(sqlite3* db, const std::string& file, int busy_timeout_ms, bool writable) {
  sqlite3_busy_timeout(db, busy_timeout_ms);
  if (Status s = Exec(db, "PRAGMA foreign_keys=ON", file + ": enable foreign keys"); !s) return s;
  if (!writable) return OkStatus();
  Result<std::string> mode = QueryText(db, "PRAGMA journal_mode=WAL", file + ": set WAL mode");
  if (!mode) return mode.error();
  if (*mode != "wal")
    return MakeError(Error::Code::kIo, file + ": journal_mode is '" + *mode + "', WAL could not be enabled");
  return Exec(db, "PRAGMA synchronous=FULL", file + ": set synchronous=FULL");
}

// What a store's header must say: application_id, user_version, and names for messages.
struct StoreKind {
  int application_id;
  int schema_version;
  const char* name;        // "standcal run store"
  const char* short_name;  // "store"
};

// The checks every open of an existing store makes before using it: the first
// read is where SQLite notices a file that is not a database (or one locked by
// a process recovering its WAL, which is waited for up to busy_timeout_ms,
// set by the caller); then ours (application_id), of the schema version this
// software reads, and passing PRAGMA quick_check. Errors name the file.
inline Status CheckHeader(sqlite3* db, const std::string& f, const StoreKind& kind, int busy_timeout_ms) {
  Result<int64_t> app = QueryInt(db, "PRAGMA application_id", f + ": read header");
  if (!app) {
    const int code = sqlite3_errcode(db);
    if (code == SQLITE_BUSY || code == SQLITE_LOCKED)
      return MakeError(Error::Code::kIo, app.error().message + " (another process held the " + kind.short_name +
                                             " locked for " + std::to_string(busy_timeout_ms) + " ms)");
    return MakeError(Error::Code::kIo, app.error().message + " (corrupt or not SQLite)");
  }
  if (*app != kind.application_id)
    return MakeError(Error::Code::kIo, f + ": not a " + kind.name + " (application_id " + std::to_string(*app) + ")");
  Result<int64_t> version = QueryInt(db, "PRAGMA user_version", f + ": read schema version");
  if (!version) return version.error();
  if (*version != kind.schema_version)
    return MakeError(Error::Code::kIo, f + ": schema version " + std::to_string(*version) +
                                           ", this software reads version " + std::to_string(kind.schema_version));
  Result<std::string> quick = QueryText(db, "PRAGMA quick_check", f + ": quick_check");
  if (!quick) return quick.error();
  if (*quick != "ok") return MakeError(Error::Code::kIo, f + ": damaged: " + *quick);
  return OkStatus();
}

// Under the write lock: a brand-new (empty) database gets `schema` and the
// kind's header; anything else must already be ours (CheckHeader decides,
// after this). Two processes creating the store at once are serialised by
// BEGIN IMMEDIATE, so the second finds the schema in place.
inline Status InitialiseIfNew(sqlite3* db, const std::string& f, const StoreKind& kind, const char* schema) {
  Transaction tx(db);
  if (Status s = tx.Begin(); !s) return MakeError(Error::Code::kIo, f + ": " + s.error().message);
  Result<int64_t> app = QueryInt(db, "PRAGMA application_id", f + ": read header");
  if (!app) return MakeError(Error::Code::kIo, app.error().message + " (corrupt or not SQLite)");
  Result<int64_t> tables = QueryInt(db, "SELECT COUNT(*) FROM sqlite_master", f + ": list tables");
  if (!tables) return tables.error();
  if (*app != 0 || *tables != 0) return OkStatus();  // existing (rolled back: nothing written)
  if (Status s = Exec(db, schema, f + ": create schema"); !s) return s;
  const std::string pragmas = "PRAGMA application_id=" + std::to_string(kind.application_id) +
                              "; PRAGMA user_version=" + std::to_string(kind.schema_version);
  if (Status s = Exec(db, pragmas.c_str(), f + ": set schema version"); !s) return s;
  return tx.Commit();
}

}  // namespace standcal::store::sql
