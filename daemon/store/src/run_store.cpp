#include "standcal/store/run_store.hpp"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <random>

#include "sqlite_db.hpp"
#include "standcal/store/sha256.hpp"

namespace standcal::store {

namespace fs = std::filesystem;

namespace {

// 'STCL': marks the file as a standcal run store, so Open refuses any other
// SQLite file (or an empty file, which SQLite would happily treat as empty).
constexpr int kApplicationId = 0x5354434C;
constexpr int kSchemaVersion = 1;
constexpr const char* kStoreFileName = "run.sqlite";

constexpr const char* kSchema = R"sql(
CREATE TABLE run (
  id               INTEGER PRIMARY KEY CHECK (id = 1),
  run_id           TEXT NOT NULL,
  created_utc      TEXT NOT NULL,
  updated_utc      TEXT NOT NULL,
  config_text      TEXT NOT NULL,
  config_hash      TEXT NOT NULL,
  software_version TEXT NOT NULL,
  block_serial     TEXT NOT NULL,
  stand            TEXT NOT NULL,
  state            TEXT NOT NULL CHECK (state IN ('running','paused','completed','failed','aborted')),
  failure_reason   TEXT NOT NULL DEFAULT ''
);
CREATE TABLE planned_position (
  idx       INTEGER PRIMARY KEY,
  alpha_deg REAL NOT NULL,
  beta_deg  REAL NOT NULL
);
CREATE TABLE measured_position (
  idx INTEGER NOT NULL REFERENCES planned_position(idx),
  attempt INTEGER NOT NULL CHECK (attempt >= 1),
  planned_alpha_deg REAL, planned_beta_deg REAL,
  reached_alpha_deg REAL, reached_beta_deg REAL,
  alpha_mean_deg REAL, alpha_spread_deg REAL, alpha_trend_deg_s REAL, alpha_trend_stderr REAL,
  alpha_samples INTEGER,
  beta_mean_deg REAL, beta_spread_deg REAL, beta_trend_deg_s REAL, beta_trend_stderr REAL,
  beta_samples INTEGER,
  temperature_mean_c REAL,
  passed INTEGER NOT NULL CHECK (passed IN (0, 1)),
  started_utc TEXT NOT NULL,
  finished_utc TEXT NOT NULL,
  PRIMARY KEY (idx, attempt)
);
CREATE TABLE measured_accel (
  idx INTEGER NOT NULL,
  attempt INTEGER NOT NULL,
  accel INTEGER NOT NULL CHECK (accel BETWEEN 1 AND 3),
  mean REAL, spread REAL, trend_per_s REAL, trend_stderr REAL,
  samples_kept INTEGER NOT NULL,
  samples_total INTEGER NOT NULL,
  transient_cut_s REAL,
  reliable_interval_found INTEGER NOT NULL CHECK (reliable_interval_found IN (0, 1)),
  PRIMARY KEY (idx, attempt, accel),
  FOREIGN KEY (idx, attempt) REFERENCES measured_position(idx, attempt)
);
CREATE TABLE check_failure (
  idx INTEGER NOT NULL,
  attempt INTEGER NOT NULL,
  seq INTEGER NOT NULL,
  reason TEXT NOT NULL,
  PRIMARY KEY (idx, attempt, seq),
  FOREIGN KEY (idx, attempt) REFERENCES measured_position(idx, attempt)
);
CREATE TABLE event (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  time_utc TEXT NOT NULL,
  level TEXT NOT NULL CHECK (level IN ('debug','info','warning','error')),
  text TEXT NOT NULL
);
CREATE TABLE raw_sample (
  idx INTEGER NOT NULL,
  attempt INTEGER NOT NULL,
  source TEXT NOT NULL CHECK (source IN ('angle','accel')),
  t_s REAL NOT NULL,
  v1 REAL, v2 REAL, v3 REAL, temperature_c REAL,
  FOREIGN KEY (idx, attempt) REFERENCES measured_position(idx, attempt)
);
CREATE INDEX raw_sample_by_attempt ON raw_sample(idx, attempt, source);
)sql";

using sql::ApplyConnectionPragmas;
using sql::CheckHeader;
using sql::Exec;
using sql::QueryInt;
using sql::QueryText;
using sql::SqlError;
using sql::Stmt;
using sql::SyncDirectory;
using sql::Transaction;

std::string OneLine(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::replace(s.begin(), s.end(), '\r', ' ');
  return s;
}

// Reads a measured_position row (columns as in kSelectMeasured) into `m`.
constexpr const char* kSelectMeasured =
    "SELECT idx, attempt, planned_alpha_deg, planned_beta_deg, reached_alpha_deg,"
    " reached_beta_deg, alpha_mean_deg, alpha_spread_deg, alpha_trend_deg_s,"
    " alpha_trend_stderr, alpha_samples, beta_mean_deg, beta_spread_deg, beta_trend_deg_s,"
    " beta_trend_stderr, beta_samples, temperature_mean_c, passed, started_utc, finished_utc"
    " FROM measured_position";

MeasuredPosition ReadMeasuredRow(const Stmt& s) {
  MeasuredPosition m;
  m.index = static_cast<int>(s.Int(0));
  m.attempt = static_cast<int>(s.Int(1));
  m.planned_alpha_deg = s.Double(2);
  m.planned_beta_deg = s.Double(3);
  m.reached_alpha_deg = s.Double(4);
  m.reached_beta_deg = s.Double(5);
  m.alpha = {s.Double(6), s.Double(7), s.Double(8), s.Double(9), s.Int(10)};
  m.beta = {s.Double(11), s.Double(12), s.Double(13), s.Double(14), s.Int(15)};
  m.temperature_mean_c = s.Double(16);
  m.passed = s.Int(17) != 0;
  m.started_utc = s.Text(18);
  m.finished_utc = s.Text(19);
  return m;
}

// Loads accelerometer rows and failure reasons for the given records.
Status FillDetails(sqlite3* db, std::vector<MeasuredPosition>& records) {
  Stmt acc(db,
           "SELECT accel, mean, spread, trend_per_s, trend_stderr, samples_kept, samples_total,"
           " transient_cut_s, reliable_interval_found FROM measured_accel"
           " WHERE idx = ?1 AND attempt = ?2 ORDER BY accel");
  Stmt fail(db, "SELECT reason FROM check_failure WHERE idx = ?1 AND attempt = ?2 ORDER BY seq");
  if (!acc.ok() || !fail.ok()) return SqlError(db, "prepare position details");
  for (MeasuredPosition& m : records) {
    acc.Reset();
    acc.Bind(1, m.index).Bind(2, m.attempt);
    int rc;
    while ((rc = acc.Step()) == SQLITE_ROW) {
      const int p = static_cast<int>(acc.Int(0)) - 1;
      if (p < 0 || p >= checks::kNumAccelerometers) continue;
      StoredAccel& a = m.accel[p];
      a.kept = {acc.Double(1), acc.Double(2), acc.Double(3), acc.Double(4), acc.Int(5)};
      a.samples_total = acc.Int(6);
      a.transient_cut_s = acc.Double(7);
      a.reliable_interval_found = acc.Int(8) != 0;
    }
    if (rc != SQLITE_DONE) return SqlError(db, "read accelerometer rows");
    fail.Reset();
    fail.Bind(1, m.index).Bind(2, m.attempt);
    while ((rc = fail.Step()) == SQLITE_ROW) m.failures.push_back(fail.Text(0));
    if (rc != SQLITE_DONE) return SqlError(db, "read check failures");
  }
  return OkStatus();
}

StoredSeriesStats ToStored(const checks::SeriesStats& s) {
  return {s.mean, s.spread, s.slope, s.slope_stderr, static_cast<int64_t>(s.count)};
}

}  // namespace

const char* ToString(RunState state) {
  switch (state) {
    case RunState::kRunning:
      return "running";
    case RunState::kPaused:
      return "paused";
    case RunState::kCompleted:
      return "completed";
    case RunState::kFailed:
      return "failed";
    case RunState::kAborted:
      return "aborted";
  }
  return "?";
}

std::optional<RunState> RunStateFromString(const std::string& text) {
  for (RunState s :
       {RunState::kRunning, RunState::kPaused, RunState::kCompleted, RunState::kFailed, RunState::kAborted})
    if (text == ToString(s)) return s;
  return std::nullopt;
}

const char* ToString(EventLevel level) {
  switch (level) {
    case EventLevel::kDebug:
      return "debug";
    case EventLevel::kInfo:
      return "info";
    case EventLevel::kWarning:
      return "warning";
    case EventLevel::kError:
      return "error";
  }
  return "?";
}

namespace {
std::optional<EventLevel> EventLevelFromString(const std::string& text) {
  for (EventLevel l : {EventLevel::kDebug, EventLevel::kInfo, EventLevel::kWarning, EventLevel::kError})
    if (text == ToString(l)) return l;
  return std::nullopt;
}
}  // namespace

std::string UtcNowIso8601() {
  const auto now = std::chrono::system_clock::now();
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  const std::time_t secs = std::chrono::system_clock::to_time_t(now);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return fmt::format("{}.{:03}Z", buf, static_cast<int>(ms));
}

std::string MakeRunId() {
  const std::time_t secs = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
  std::random_device rd;
  return fmt::format("{}-{:04x}", buf, static_cast<unsigned>(rd() & 0xffff));
}

MeasuredPosition MakeMeasuredPosition(const PlannedPosition& planned, int attempt, const drivers::AnglePair& reached,
                                      const checks::PositionCheckResult& checked, std::string started_utc,
                                      std::string finished_utc) {
  MeasuredPosition m;
  m.index = planned.index;
  m.attempt = attempt;
  m.planned_alpha_deg = planned.alpha_deg;
  m.planned_beta_deg = planned.beta_deg;
  m.reached_alpha_deg = reached.alpha_deg;
  m.reached_beta_deg = reached.beta_deg;
  m.alpha = ToStored(checked.alpha);
  m.beta = ToStored(checked.beta);
  for (int p = 0; p < checks::kNumAccelerometers; ++p) {
    const checks::AccelCheck& a = checked.accel[p];
    m.accel[p].kept = ToStored(a.cut.kept);
    m.accel[p].samples_total = static_cast<int64_t>(a.full.count);
    m.accel[p].transient_cut_s = a.cut.cut_s;
    m.accel[p].reliable_interval_found = a.cut.found;
  }
  m.temperature_mean_c = checked.temperature_mean_c;
  m.passed = checked.passed;
  m.failures = checked.failures;
  m.started_utc = std::move(started_utc);
  m.finished_utc = std::move(finished_utc);
  return m;
}

RunStore::RunStore(sqlite3* db, std::string file, std::string run_dir)
    : db_(db), file_(std::move(file)), run_dir_(std::move(run_dir)) {}

RunStore::RunStore(RunStore&& o) noexcept : db_(o.db_), file_(std::move(o.file_)), run_dir_(std::move(o.run_dir_)) {
  o.db_ = nullptr;
}

RunStore& RunStore::operator=(RunStore&& o) noexcept {
  if (this != &o) {
    if (db_) sqlite3_close(db_);
    db_ = o.db_;
    o.db_ = nullptr;
    file_ = std::move(o.file_);
    run_dir_ = std::move(o.run_dir_);
  }
  return *this;
}

RunStore::~RunStore() {
  if (db_) sqlite3_close(db_);
}

Result<RunStore> RunStore::Create(const settings::RunStoreOptions& options, const NewRun& run,
                                  const std::vector<PlannedPosition>& plan) {
  if (Status s = options.Validate(); !s) return s.error();
  const std::string run_id = run.run_id.empty() ? MakeRunId() : run.run_id;
  if (run_id.find('/') != std::string::npos || run_id == "." || run_id == "..")
    return MakeError(Error::Code::kInvalidArgument, "run id '" + run_id + "' is not a file name");
  for (std::size_t i = 0; i < plan.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (plan[i].index == plan[j].index)
        return MakeError(Error::Code::kInvalidArgument,
                         "plan index " + std::to_string(plan[i].index) + " appears twice");

  std::error_code ec;
  const fs::path data_dir(options.data_dir);
  fs::create_directories(data_dir, ec);
  if (ec) return MakeError(Error::Code::kIo, options.data_dir + ": cannot create: " + ec.message());
  const fs::path run_dir = data_dir / run_id;
  if (::mkdir(run_dir.c_str(), 0750) != 0 && errno != EEXIST)
    return MakeError(Error::Code::kIo, run_dir.string() + ": cannot create: " + std::strerror(errno));
  const fs::path file = run_dir / kStoreFileName;
  // O_EXCL: an existing store (perhaps the only copy of a day's measurements)
  // is never reopened as new or truncated.
  int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0640);
  if (fd < 0)
    return MakeError(errno == EEXIST ? Error::Code::kInvalidArgument : Error::Code::kIo,
                     file.string() + ": cannot create: " + std::strerror(errno) +
                         (errno == EEXIST ? " (a run store already exists; it is not replaced)" : ""));
  ::close(fd);
  SyncDirectory(run_dir);
  SyncDirectory(data_dir);

  sqlite3* db = nullptr;
  if (sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX, nullptr) != SQLITE_OK) {
    Error e = SqlError(db, file.string() + ": open");
    sqlite3_close(db);
    return e;
  }
  RunStore store(db, file.string(), run_dir.string());
  if (Status s = ApplyConnectionPragmas(db, store.file_, options.busy_timeout_ms, true); !s) return s.error();

  Transaction tx(db);
  if (Status s = tx.Begin(); !s) return s.error();
  if (Status s = Exec(db, kSchema, store.file_ + ": create schema"); !s) return s.error();
  const std::string pragmas = "PRAGMA application_id=" + std::to_string(kApplicationId) +
                              "; PRAGMA user_version=" + std::to_string(kSchemaVersion);
  if (Status s = Exec(db, pragmas.c_str(), store.file_ + ": set schema version"); !s) return s.error();
  const std::string now = UtcNowIso8601();
  Stmt ins(db,
           "INSERT INTO run (id, run_id, created_utc, updated_utc, config_text, config_hash,"
           " software_version, block_serial, stand, state) VALUES (1,?1,?2,?2,?3,?4,?5,?6,?7,"
           "'running')");
  ins.Bind(1, run_id).Bind(2, now).Bind(3, run.config_text).Bind(4, Sha256Hex(run.config_text));
  ins.Bind(5, run.software_version).Bind(6, run.block_serial).Bind(7, run.stand);
  if (Status s = ins.Run(store.file_ + ": insert run"); !s) return s.error();
  Stmt pos(db, "INSERT INTO planned_position (idx, alpha_deg, beta_deg) VALUES (?1, ?2, ?3)");
  for (const PlannedPosition& p : plan) {
    pos.Reset();
    pos.Bind(1, p.index).Bind(2, p.alpha_deg).Bind(3, p.beta_deg);
    if (Status s = pos.Run(store.file_ + ": insert plan"); !s) return s.error();
  }
  if (Status s = tx.Commit(); !s) return s.error();
  return store;
}

Result<RunStore> RunStore::Open(const std::string& path, Mode mode, int busy_timeout_ms) {
  std::error_code ec;
  fs::path file(path);
  if (fs::is_directory(file, ec)) file /= kStoreFileName;
  if (!fs::exists(file, ec)) return MakeError(Error::Code::kIo, file.string() + ": no run store here");
  const int flags = (mode == Mode::kReadOnly ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE) |
                    SQLITE_OPEN_NOMUTEX;  // never SQLITE_OPEN_CREATE
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(file.c_str(), &db, flags, nullptr) != SQLITE_OK) {
    Error e = SqlError(db, file.string() + ": open");
    sqlite3_close(db);
    return e;
  }
  RunStore store(db, file.string(), file.parent_path().string());
  const std::string& f = store.file_;
  // The busy timeout before the first read: after a crash the first
  // connection to a WAL store recovers the WAL under an exclusive lock, and a
  // second one (a resuming daemon and a report, say) opening at that moment
  // must wait for it, not fail (seen: "database is locked" at resume).
  sqlite3_busy_timeout(db, busy_timeout_ms);
  if (Status s = CheckHeader(db, f, {kApplicationId, kSchemaVersion, "standcal run store", "store"}, busy_timeout_ms);
      !s)
    return s.error();
  if (Status s = ApplyConnectionPragmas(db, f, busy_timeout_ms, mode == Mode::kReadWrite); !s) return s.error();
  return store;
}

Result<RunMetadata> RunStore::Metadata() const {
  Stmt s(db_,
         "SELECT run_id, created_utc, updated_utc, config_text, config_hash, software_version,"
         " block_serial, stand, state, failure_reason FROM run WHERE id = 1");
  if (!s.ok()) return SqlError(db_, file_ + ": read run");
  int rc = s.Step();
  if (rc == SQLITE_DONE) return MakeError(Error::Code::kIo, file_ + ": the run row is missing");
  if (rc != SQLITE_ROW) return SqlError(db_, file_ + ": read run");
  RunMetadata m;
  m.run_id = s.Text(0);
  m.created_utc = s.Text(1);
  m.updated_utc = s.Text(2);
  m.config_text = s.Text(3);
  m.config_hash = s.Text(4);
  m.software_version = s.Text(5);
  m.block_serial = s.Text(6);
  m.stand = s.Text(7);
  std::optional<RunState> state = RunStateFromString(s.Text(8));
  if (!state) return MakeError(Error::Code::kIo, file_ + ": unknown run state '" + s.Text(8) + "'");
  m.state = *state;
  m.failure_reason = s.Text(9);
  return m;
}

Result<std::vector<PlannedPosition>> RunStore::Plan() const {
  Stmt s(db_, "SELECT idx, alpha_deg, beta_deg FROM planned_position ORDER BY idx");
  if (!s.ok()) return SqlError(db_, file_ + ": read plan");
  std::vector<PlannedPosition> plan;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) plan.push_back({static_cast<int>(s.Int(0)), s.Double(1), s.Double(2)});
  if (rc != SQLITE_DONE) return SqlError(db_, file_ + ": read plan");
  return plan;
}

Status RunStore::StorePosition(const MeasuredPosition& m, const checks::PositionSeries* raw) {
  Transaction tx(db_);
  if (Status s = tx.Begin(); !s) return s;
  Stmt pos(db_,
           "INSERT INTO measured_position (idx, attempt, planned_alpha_deg, planned_beta_deg,"
           " reached_alpha_deg, reached_beta_deg, alpha_mean_deg, alpha_spread_deg,"
           " alpha_trend_deg_s, alpha_trend_stderr, alpha_samples, beta_mean_deg,"
           " beta_spread_deg, beta_trend_deg_s, beta_trend_stderr, beta_samples,"
           " temperature_mean_c, passed, started_utc, finished_utc)"
           " VALUES (?1,?2,?3,?4,?5,?6,?7,?8,?9,?10,?11,?12,?13,?14,?15,?16,?17,?18,?19,?20)");
  pos.Bind(1, m.index).Bind(2, m.attempt).Bind(3, m.planned_alpha_deg).Bind(4, m.planned_beta_deg);
  pos.Bind(5, m.reached_alpha_deg).Bind(6, m.reached_beta_deg);
  pos.Bind(7, m.alpha.mean).Bind(8, m.alpha.spread).Bind(9, m.alpha.trend_per_s);
  pos.Bind(10, m.alpha.trend_stderr).Bind(11, m.alpha.samples);
  pos.Bind(12, m.beta.mean).Bind(13, m.beta.spread).Bind(14, m.beta.trend_per_s);
  pos.Bind(15, m.beta.trend_stderr).Bind(16, m.beta.samples);
  pos.Bind(17, m.temperature_mean_c).Bind(18, m.passed ? 1 : 0);
  pos.Bind(19, m.started_utc).Bind(20, m.finished_utc);
  const std::string where =
      file_ + ": store position " + std::to_string(m.index) + " attempt " + std::to_string(m.attempt);
  if (Status s = pos.Run(where); !s) return s;

  Stmt acc(db_,
           "INSERT INTO measured_accel (idx, attempt, accel, mean, spread, trend_per_s,"
           " trend_stderr, samples_kept, samples_total, transient_cut_s, reliable_interval_found)"
           " VALUES (?1,?2,?3,?4,?5,?6,?7,?8,?9,?10,?11)");
  for (int p = 0; p < checks::kNumAccelerometers; ++p) {
    const StoredAccel& a = m.accel[p];
    acc.Reset();
    acc.Bind(1, m.index).Bind(2, m.attempt).Bind(3, p + 1).Bind(4, a.kept.mean);
    acc.Bind(5, a.kept.spread).Bind(6, a.kept.trend_per_s).Bind(7, a.kept.trend_stderr);
    acc.Bind(8, a.kept.samples).Bind(9, a.samples_total).Bind(10, a.transient_cut_s);
    acc.Bind(11, a.reliable_interval_found ? 1 : 0);
    if (Status s = acc.Run(where); !s) return s;
  }
  Stmt fail(db_, "INSERT INTO check_failure (idx, attempt, seq, reason) VALUES (?1,?2,?3,?4)");
  for (std::size_t i = 0; i < m.failures.size(); ++i) {
    fail.Reset();
    fail.Bind(1, m.index).Bind(2, m.attempt).Bind(3, static_cast<int64_t>(i));
    fail.Bind(4, OneLine(m.failures[i]));
    if (Status s = fail.Run(where); !s) return s;
  }
  if (raw) {
    Stmt r(db_,
           "INSERT INTO raw_sample (idx, attempt, source, t_s, v1, v2, v3, temperature_c)"
           " VALUES (?1,?2,?3,?4,?5,?6,?7,?8)");
    const std::size_t na = std::min({raw->angle_t_s.size(), raw->alpha_deg.size(), raw->beta_deg.size()});
    for (std::size_t i = 0; i < na; ++i) {
      r.Reset();
      r.Bind(1, m.index).Bind(2, m.attempt).Bind(3, "angle").Bind(4, raw->angle_t_s[i]);
      r.Bind(5, raw->alpha_deg[i]).Bind(6, raw->beta_deg[i]);
      if (Status s = r.Run(where + " raw angles"); !s) return s;
    }
    std::size_t nb = raw->accel_t_s.size();
    for (const auto& ch : raw->accel) nb = std::min(nb, ch.size());
    for (std::size_t i = 0; i < nb; ++i) {
      r.Reset();
      r.Bind(1, m.index).Bind(2, m.attempt).Bind(3, "accel").Bind(4, raw->accel_t_s[i]);
      r.Bind(5, raw->accel[0][i]).Bind(6, raw->accel[1][i]).Bind(7, raw->accel[2][i]);
      r.Bind(8, i < raw->temperature_c.size() ? raw->temperature_c[i] : checks::kNaN);
      if (Status s = r.Run(where + " raw samples"); !s) return s;
    }
  }
  Stmt touch(db_, "UPDATE run SET updated_utc = ?1 WHERE id = 1");
  touch.Bind(1, UtcNowIso8601());
  if (Status s = touch.Run(where); !s) return s;
  return tx.Commit();
}

Result<std::vector<MeasuredPosition>> RunStore::MeasuredPositions() const {
  const std::string sql = std::string(kSelectMeasured) + " ORDER BY idx, attempt";
  Stmt s(db_, sql.c_str());
  if (!s.ok()) return SqlError(db_, file_ + ": read positions");
  std::vector<MeasuredPosition> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out.push_back(ReadMeasuredRow(s));
  if (rc != SQLITE_DONE) return SqlError(db_, file_ + ": read positions");
  if (Status st = FillDetails(db_, out); !st) return st.error();
  return out;
}

Result<std::vector<MeasuredPosition>> RunStore::CompletedPositions() const {
  const std::string sql = std::string(kSelectMeasured) +
                          " m WHERE passed = 1 AND attempt = (SELECT MAX(attempt) FROM"
                          " measured_position n WHERE n.idx = m.idx AND n.passed = 1)"
                          " ORDER BY idx";
  Stmt s(db_, sql.c_str());
  if (!s.ok()) return SqlError(db_, file_ + ": read completed positions");
  std::vector<MeasuredPosition> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out.push_back(ReadMeasuredRow(s));
  if (rc != SQLITE_DONE) return SqlError(db_, file_ + ": read completed positions");
  if (Status st = FillDetails(db_, out); !st) return st.error();
  return out;
}

Result<std::vector<PlannedPosition>> RunStore::PendingPositions() const {
  Stmt s(db_,
         "SELECT idx, alpha_deg, beta_deg FROM planned_position p WHERE NOT EXISTS"
         " (SELECT 1 FROM measured_position m WHERE m.idx = p.idx AND m.passed = 1) ORDER BY idx");
  if (!s.ok()) return SqlError(db_, file_ + ": read pending positions");
  std::vector<PlannedPosition> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out.push_back({static_cast<int>(s.Int(0)), s.Double(1), s.Double(2)});
  if (rc != SQLITE_DONE) return SqlError(db_, file_ + ": read pending positions");
  return out;
}

Result<int> RunStore::AttemptCount(int index) const {
  Stmt s(db_, "SELECT COALESCE(MAX(attempt), 0) FROM measured_position WHERE idx = ?1");
  s.Bind(1, index);
  if (s.Step() != SQLITE_ROW) return SqlError(db_, file_ + ": count attempts");
  return static_cast<int>(s.Int(0));
}

Result<checks::PositionSeries> RunStore::RawSamples(int index, int attempt) const {
  Stmt s(db_,
         "SELECT source, t_s, v1, v2, v3, temperature_c FROM raw_sample"
         " WHERE idx = ?1 AND attempt = ?2 ORDER BY rowid");
  s.Bind(1, index).Bind(2, attempt);
  checks::PositionSeries out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    if (s.Text(0) == "angle") {
      out.angle_t_s.push_back(s.Double(1));
      out.alpha_deg.push_back(s.Double(2));
      out.beta_deg.push_back(s.Double(3));
    } else {
      out.accel_t_s.push_back(s.Double(1));
      for (int p = 0; p < checks::kNumAccelerometers; ++p) out.accel[p].push_back(s.Double(2 + p));
      out.temperature_c.push_back(s.Double(5));
    }
  }
  if (rc != SQLITE_DONE) return SqlError(db_, file_ + ": read raw samples");
  return out;
}

Status RunStore::MarkState(RunState state, const std::string& reason) {
  Stmt s(db_, "UPDATE run SET state = ?1, failure_reason = ?2, updated_utc = ?3 WHERE id = 1");
  s.Bind(1, ToString(state)).Bind(2, OneLine(reason)).Bind(3, UtcNowIso8601());
  return s.Run(file_ + ": mark run " + ToString(state));
}

Status RunStore::AddEvent(EventLevel level, const std::string& text) {
  Stmt s(db_, "INSERT INTO event (time_utc, level, text) VALUES (?1, ?2, ?3)");
  s.Bind(1, UtcNowIso8601()).Bind(2, ToString(level)).Bind(3, text);
  return s.Run(file_ + ": add event");
}

Result<std::vector<StoredEvent>> RunStore::Events() const {
  Stmt s(db_, "SELECT id, time_utc, level, text FROM event ORDER BY id");
  if (!s.ok()) return SqlError(db_, file_ + ": read events");
  std::vector<StoredEvent> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    StoredEvent e;
    e.id = s.Int(0);
    e.time_utc = s.Text(1);
    e.level = EventLevelFromString(s.Text(2)).value_or(EventLevel::kInfo);
    e.text = s.Text(3);
    out.push_back(std::move(e));
  }
  if (rc != SQLITE_DONE) return SqlError(db_, file_ + ": read events");
  return out;
}

Status RunStore::IntegrityCheck() const {
  Stmt s(db_, "PRAGMA integrity_check");
  if (!s.ok()) return SqlError(db_, file_ + ": integrity_check");
  std::string findings;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    const std::string line = s.Text(0);
    if (line == "ok") continue;
    if (!findings.empty()) findings += "; ";
    findings += line;
  }
  if (rc != SQLITE_DONE) return SqlError(db_, file_ + ": integrity_check");
  if (!findings.empty()) return MakeError(Error::Code::kIo, file_ + ": damaged: " + findings);
  // Foreign keys are not covered by integrity_check.
  Stmt fk(db_, "PRAGMA foreign_key_check");
  if (fk.Step() == SQLITE_ROW)
    return MakeError(Error::Code::kIo, file_ + ": foreign key violation in table " + fk.Text(0));
  return OkStatus();
}

Result<std::optional<std::string>> FindUnfinishedRun(const std::string& data_dir) {
  std::error_code ec;
  if (!fs::exists(data_dir, ec)) return std::optional<std::string>();
  fs::directory_iterator it(data_dir, ec);
  if (ec) return MakeError(Error::Code::kIo, data_dir + ": cannot list: " + ec.message());
  std::optional<std::string> best;
  std::string best_created;
  for (const fs::directory_entry& entry : it) {
    if (!entry.is_directory(ec)) continue;
    const fs::path file = entry.path() / kStoreFileName;
    if (!fs::exists(file, ec)) continue;  // not a run directory
    Result<RunStore> store = RunStore::Open(entry.path().string(), RunStore::Mode::kReadOnly);
    if (!store)
      return MakeError(Error::Code::kIo, "cannot inspect run " + entry.path().string() + ": " + store.error().message);
    Result<RunMetadata> meta = store->Metadata();
    if (!meta) return meta.error();
    if (!IsUnfinished(meta->state)) continue;
    // ISO 8601 UTC strings sort in time order; ties broken by path for determinism.
    const std::string key = meta->created_utc + "|" + entry.path().string();
    if (!best || key > best_created) {
      best = entry.path().string();
      best_created = key;
    }
  }
  return best;
}

}  // namespace standcal::store
