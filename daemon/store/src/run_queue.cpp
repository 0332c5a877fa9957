#include "standcal/store/run_queue.hpp"

#include <sqlite3.h>

#include <filesystem>

#include "sqlite_db.hpp"
#include "standcal/store/run_store.hpp"

namespace standcal::store {

namespace fs = std::filesystem;

namespace {

// 'STCQ': marks the file as a standcal run queue.
constexpr int kApplicationId = 0x53544351;
constexpr int kSchemaVersion = 1;
const sql::StoreKind kQueueKind{kApplicationId, kSchemaVersion, "standcal run queue", "queue"};

constexpr const char* kSchema = R"sql(
CREATE TABLE item (
  id            INTEGER PRIMARY KEY AUTOINCREMENT,
  config_path   TEXT NOT NULL,
  submitted_utc TEXT NOT NULL,
  repeat_index  INTEGER NOT NULL CHECK (repeat_index >= 1),
  repeat_total  INTEGER NOT NULL CHECK (repeat_total >= repeat_index),
  state         TEXT NOT NULL CHECK (state IN ('pending','running','completed','failed','aborted','cancelled')),
  run_id        TEXT NOT NULL DEFAULT '',
  started_utc   TEXT NOT NULL DEFAULT '',
  ended_utc     TEXT NOT NULL DEFAULT '',
  reason        TEXT NOT NULL DEFAULT ''
);
CREATE UNIQUE INDEX one_running ON item(state) WHERE state = 'running';
CREATE TABLE flags (
  id           INTEGER PRIMARY KEY CHECK (id = 1),
  paused       INTEGER NOT NULL CHECK (paused IN (0, 1)),
  pause_reason TEXT NOT NULL
);
INSERT INTO flags VALUES (1, 0, '');
)sql";

constexpr const char* kSelectItem =
    "SELECT id, config_path, submitted_utc, repeat_index, repeat_total, state, run_id, started_utc,"
    " ended_utc, reason FROM item ";

QueueItem ReadItem(const sql::Stmt& s) {
  QueueItem q;
  q.id = s.Int(0);
  q.config_path = s.Text(1);
  q.submitted_utc = s.Text(2);
  q.repeat_index = static_cast<int>(s.Int(3));
  q.repeat_total = static_cast<int>(s.Int(4));
  q.state = QueueItemStateFromString(s.Text(5)).value_or(QueueItemState::kFailed);
  q.run_id = s.Text(6);
  q.started_utc = s.Text(7);
  q.ended_utc = s.Text(8);
  q.reason = s.Text(9);
  return q;
}

}  // namespace

const char* ToString(QueueItemState state) {
  switch (state) {
    case QueueItemState::kPending:
      return "pending";
    case QueueItemState::kRunning:
      return "running";
    case QueueItemState::kCompleted:
      return "completed";
    case QueueItemState::kFailed:
      return "failed";
    case QueueItemState::kAborted:
      return "aborted";
    case QueueItemState::kCancelled:
      return "cancelled";
  }
  return "?";
}

std::optional<QueueItemState> QueueItemStateFromString(const std::string& text) {
  for (QueueItemState s : {QueueItemState::kPending, QueueItemState::kRunning, QueueItemState::kCompleted,
                           QueueItemState::kFailed, QueueItemState::kAborted, QueueItemState::kCancelled})
    if (text == ToString(s)) return s;
  return std::nullopt;
}

void RunQueue::Closer::operator()(sqlite3* db) const { sqlite3_close(db); }
RunQueue::RunQueue(sqlite3* db, std::string file) : handle_(db), file_(std::move(file)) {}

Result<RunQueue> RunQueue::Open(const std::string& data_dir, int busy_timeout_ms) {
  std::error_code ec;
  fs::create_directories(data_dir, ec);
  if (ec) return MakeError(Error::Code::kIo, data_dir + ": cannot create: " + ec.message());
  const fs::path file = fs::path(data_dir) / kQueueFileName;
  const bool existed = fs::exists(file, ec);
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr) !=
      SQLITE_OK) {
    Error e = sql::SqlError(db, file.string() + ": open");
    sqlite3_close(db);
    return e;
  }
  RunQueue queue(db, file.string());
  sqlite3_busy_timeout(db, busy_timeout_ms);
  if (Status s = sql::InitialiseIfNew(db, queue.file_, kQueueKind, kSchema); !s) return s.error();
  if (!existed) sql::SyncDirectory(data_dir);
  if (Status s = sql::CheckHeader(db, queue.file_, kQueueKind, busy_timeout_ms); !s) return s.error();
  if (Status s = sql::ApplyConnectionPragmas(db, queue.file_, busy_timeout_ms, true); !s) return s.error();
  return queue;
}

Result<std::vector<int64_t>> RunQueue::Submit(const std::string& config_path, int repeat) {
  if (repeat < 1 || repeat > kMaxRepeat)
    return MakeError(Error::Code::kInvalidArgument,
                     "repeat must be in [1, " + std::to_string(kMaxRepeat) + "], not " + std::to_string(repeat));
  if (config_path.empty() || config_path[0] != '/')
    return MakeError(Error::Code::kInvalidArgument, "the configuration path must be absolute: '" + config_path + "'");
  sql::Transaction tx(db());
  if (Status s = tx.Begin(); !s) return s.error();
  sql::Stmt ins(db(),
                "INSERT INTO item (config_path, submitted_utc, repeat_index, repeat_total, state)"
                " VALUES (?1, ?2, ?3, ?4, 'pending')");
  if (!ins.ok()) return sql::SqlError(db(), file_ + ": prepare submit");
  const std::string now = UtcNowIso8601();
  std::vector<int64_t> ids;
  for (int k = 1; k <= repeat; ++k) {
    ins.Reset();
    ins.Bind(1, config_path).Bind(2, now).Bind(3, k).Bind(4, repeat);
    if (Status s = ins.Run(file_ + ": submit"); !s) return s.error();
    ids.push_back(sqlite3_last_insert_rowid(db()));
  }
  if (Status s = tx.Commit(); !s) return s.error();
  return ids;
}

Result<std::vector<QueueItem>> RunQueue::List() const {
  sql::Stmt s(db(), (std::string(kSelectItem) + "ORDER BY id").c_str());
  if (!s.ok()) return sql::SqlError(db(), file_ + ": prepare list");
  std::vector<QueueItem> items;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) items.push_back(ReadItem(s));
  if (rc != SQLITE_DONE) return sql::SqlError(db(), file_ + ": list");
  return items;
}

Result<std::optional<QueueItem>> RunQueue::QueryOne(const char* where, int64_t id, const std::string& what) const {
  sql::Stmt s(db(), (std::string(kSelectItem) + where).c_str());
  if (!s.ok()) return sql::SqlError(db(), file_ + ": prepare " + what);
  if (id != 0) s.Bind(1, id);
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return std::optional<QueueItem>();
  if (rc != SQLITE_ROW) return sql::SqlError(db(), file_ + ": " + what);
  return std::optional<QueueItem>(ReadItem(s));
}

Result<std::optional<QueueItem>> RunQueue::Get(int64_t id) const {
  return QueryOne("WHERE id = ?1", id, "read item " + std::to_string(id));
}
Result<std::optional<QueueItem>> RunQueue::Running() const {
  return QueryOne("WHERE state = 'running'", 0, "find the running item");
}
Result<std::optional<QueueItem>> RunQueue::NextPending() const {
  return QueryOne("WHERE state = 'pending' ORDER BY id LIMIT 1", 0, "find the next pending item");
}
Result<int> RunQueue::PendingCount() const {
  Result<int64_t> n =
      sql::QueryInt(db(), "SELECT COUNT(*) FROM item WHERE state = 'pending'", file_ + ": count pending");
  if (!n) return n.error();
  return static_cast<int>(*n);
}

Status RunQueue::Transition(int64_t id, const char* from, QueueItemState to, const std::string& reason,
                            const std::string& what) {
  const bool starting = to == QueueItemState::kRunning;
  const std::string sql = std::string("UPDATE item SET state = ?2, reason = ?3, ") +
                          (starting ? "started_utc" : "ended_utc") + " = ?4 WHERE id = ?1 AND state = '" + from + "'";
  sql::Stmt s(db(), sql.c_str());
  s.Bind(1, id).Bind(2, ToString(to)).Bind(3, reason).Bind(4, UtcNowIso8601());
  if (Status st = s.Run(file_ + ": " + what); !st) return st;
  if (sqlite3_changes(db()) != 1)
    return MakeError(Error::Code::kInvalidArgument,
                     file_ + ": " + what + ": item " + std::to_string(id) + " is not " + from);
  return OkStatus();
}

Status RunQueue::Start(int64_t id) {
  return Transition(id, "pending", QueueItemState::kRunning, "", "start item " + std::to_string(id));
}

Status RunQueue::SetRunId(int64_t id, const std::string& run_id) {
  sql::Stmt s(db(), "UPDATE item SET run_id = ?2 WHERE id = ?1");
  s.Bind(1, id).Bind(2, run_id);
  return s.Run(file_ + ": record the run id of item " + std::to_string(id));
}

Status RunQueue::Finish(int64_t id, QueueItemState end, const std::string& reason) {
  if (!IsFinished(end) || end == QueueItemState::kCancelled)
    return MakeError(Error::Code::kInvalidArgument,
                     std::string("a run ends completed, failed or aborted, not ") + ToString(end));
  return Transition(id, "running", end, reason, "finish item " + std::to_string(id));
}

Result<QueueItemState> RunQueue::Cancel(int64_t id, const std::string& reason) {
  Result<std::optional<QueueItem>> item = Get(id);
  if (!item) return item.error();
  if (!*item) return MakeError(Error::Code::kInvalidArgument, "no queue item " + std::to_string(id));
  const QueueItemState state = (*item)->state;
  if (state == QueueItemState::kRunning) return state;
  if (state != QueueItemState::kPending)
    return MakeError(Error::Code::kInvalidArgument,
                     "item " + std::to_string(id) + " has already ended (" + ToString(state) + ")");
  if (Status s = Transition(id, "pending", QueueItemState::kCancelled, reason, "cancel item " + std::to_string(id)); !s)
    return s.error();
  return state;
}

Result<QueueFlags> RunQueue::Flags() const {
  sql::Stmt s(db(), "SELECT paused, pause_reason FROM flags WHERE id = 1");
  if (s.Step() != SQLITE_ROW) return sql::SqlError(db(), file_ + ": read the queue's flags");
  return QueueFlags{s.Int(0) != 0, s.Text(1)};
}

Status RunQueue::SetPaused(bool paused, const std::string& reason) {
  sql::Stmt s(db(), "UPDATE flags SET paused = ?1, pause_reason = ?2 WHERE id = 1");
  s.Bind(1, paused ? 1 : 0).Bind(2, paused ? reason : std::string());
  return s.Run(file_ + ": set paused");
}

}  // namespace standcal::store
