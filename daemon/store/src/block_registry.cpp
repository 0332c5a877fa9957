#include "standcal/store/block_registry.hpp"

#include <sqlite3.h>

#include <filesystem>

#include "sqlite_db.hpp"
#include "standcal/store/run_store.hpp"

namespace standcal::store {

namespace fs = std::filesystem;
using sql::ApplyConnectionPragmas;
using sql::CheckHeader;
using sql::Exec;
using sql::QueryInt;
using sql::SqlError;
using sql::Stmt;
using sql::SyncDirectory;
using sql::Transaction;

namespace {

// 'STCH': a standcal block history, so Open refuses any other SQLite file.
constexpr int kApplicationId = 0x53544348;
constexpr int kSchemaVersion = 1;

constexpr const char* kSchema = R"sql(
CREATE TABLE registered_run (
  run_id           TEXT PRIMARY KEY,
  block_serial     TEXT NOT NULL,
  stand            TEXT NOT NULL,
  run_started_utc  TEXT NOT NULL,
  run_finished_utc TEXT NOT NULL,
  registered_utc   TEXT NOT NULL,
  software_version TEXT NOT NULL,
  config_hash      TEXT NOT NULL,
  convention       TEXT NOT NULL CHECK (convention IN ('A1','A2')),
  sigma            REAL,
  g_model          REAL NOT NULL,
  reading_unit     TEXT NOT NULL,
  calibration_yaml TEXT NOT NULL
);
CREATE INDEX registered_run_by_block ON registered_run(block_serial, run_finished_utc);
CREATE TABLE registered_parameter (
  run_id   TEXT NOT NULL REFERENCES registered_run(run_id) ON DELETE CASCADE,
  seq      INTEGER NOT NULL,
  name     TEXT NOT NULL,
  unit     TEXT NOT NULL,
  estimate REAL,
  guaranteed_error REAL,
  a_posteriori_estimate REAL,
  a_posteriori_half_width REAL,
  PRIMARY KEY (run_id, name)
);
)sql";

bool SameDouble(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

bool SameOptional(const std::optional<double>& a, const std::optional<double>& b) {
  return a.has_value() == b.has_value() && (!a || SameDouble(*a, *b));
}

// Equal as the registry sees it: everything but the registration time and
// the calibration file's text (which carries its own writing time).
bool SameContent(const RegisteredRun& a, const RegisteredRun& b) {
  if (a.run_id != b.run_id || a.block_serial != b.block_serial || a.stand != b.stand ||
      a.run_started_utc != b.run_started_utc || a.run_finished_utc != b.run_finished_utc ||
      a.software_version != b.software_version || a.config_hash != b.config_hash || a.convention != b.convention ||
      !SameOptional(a.sigma, b.sigma) || !SameDouble(a.g_model, b.g_model) || a.reading_unit != b.reading_unit ||
      a.parameters.size() != b.parameters.size())
    return false;
  for (std::size_t i = 0; i < a.parameters.size(); ++i) {
    const auto& p = a.parameters[i];
    const auto& q = b.parameters[i];
    if (p.name != q.name || p.unit != q.unit || !SameDouble(p.estimate, q.estimate) ||
        !SameDouble(p.guaranteed_error, q.guaranteed_error) || p.a_posteriori.has_value() != q.a_posteriori.has_value())
      return false;
    if (p.a_posteriori && (!SameDouble(p.a_posteriori->estimate, q.a_posteriori->estimate) ||
                           !SameDouble(p.a_posteriori->half_width, q.a_posteriori->half_width)))
      return false;
  }
  return true;
}

const sql::StoreKind kRegistryKind{kApplicationId, kSchemaVersion, "standcal block history", "registry"};

std::optional<double> OptionalDouble(double v) { return std::isnan(v) ? std::nullopt : std::optional<double>(v); }

}  // namespace

const char* ToString(RegisterOutcome outcome) {
  switch (outcome) {
    case RegisterOutcome::kAdded:
      return "added";
    case RegisterOutcome::kUnchanged:
      return "unchanged";
    case RegisterOutcome::kUpdated:
      return "updated";
  }
  return "?";
}

RegisteredRun RegisteredRunFromCalibration(const calibration::Calibration& c, std::string calibration_yaml) {
  RegisteredRun r;
  const calibration::CalibrationMetadata& m = c.metadata;
  r.run_id = m.run_id;
  r.block_serial = m.block_serial;
  r.stand = m.stand;
  r.run_started_utc = m.run_started_utc;
  r.run_finished_utc = m.run_finished_utc;
  r.software_version = m.software_version;
  r.config_hash = m.config_hash;
  r.convention = m.convention;
  r.sigma = m.sigma;
  r.g_model = m.g_model;
  r.reading_unit = m.reading_unit;
  r.calibration_yaml = std::move(calibration_yaml);
  r.parameters = c.parameters;
  return r;
}

BlockRegistry::BlockRegistry(sqlite3* db, std::string file) : db_(db), file_(std::move(file)) {}

BlockRegistry::BlockRegistry(BlockRegistry&& o) noexcept : db_(o.db_), file_(std::move(o.file_)) { o.db_ = nullptr; }

BlockRegistry& BlockRegistry::operator=(BlockRegistry&& o) noexcept {
  if (this != &o) {
    if (db_) sqlite3_close(db_);
    db_ = o.db_;
    o.db_ = nullptr;
    file_ = std::move(o.file_);
  }
  return *this;
}

BlockRegistry::~BlockRegistry() {
  if (db_) sqlite3_close(db_);
}

Result<BlockRegistry> BlockRegistry::Open(const std::string& data_dir, Mode mode, int busy_timeout_ms) {
  std::error_code ec;
  const fs::path file = fs::path(data_dir) / kBlockRegistryFileName;
  const bool existed = fs::exists(file, ec);
  if (mode == Mode::kReadOnly && !existed)
    return MakeError(
        Error::Code::kIo,
        file.string() + ": no block history here (no completed run has been registered in " + data_dir + ")");
  if (mode == Mode::kReadWrite) {
    fs::create_directories(data_dir, ec);
    if (ec) return MakeError(Error::Code::kIo, data_dir + ": cannot create: " + ec.message());
  }
  const int flags = (mode == Mode::kReadOnly ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE) |
                    SQLITE_OPEN_NOMUTEX;
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(file.c_str(), &db, flags, nullptr) != SQLITE_OK) {
    Error e = SqlError(db, file.string() + ": open");
    sqlite3_close(db);
    return e;
  }
  BlockRegistry registry(db, file.string());
  sqlite3_busy_timeout(db, busy_timeout_ms);
  if (mode == Mode::kReadWrite) {
    if (Status s = sql::InitialiseIfNew(db, registry.file_, kRegistryKind, kSchema); !s) return s.error();
    if (!existed) SyncDirectory(data_dir);
  }
  if (Status s = CheckHeader(db, registry.file_, kRegistryKind, busy_timeout_ms); !s) return s.error();
  if (Status s = ApplyConnectionPragmas(db, registry.file_, busy_timeout_ms, mode == Mode::kReadWrite); !s)
    return s.error();
  return registry;
}

Result<std::optional<RegisteredRun>> BlockRegistry::Find(const std::string& run_id) const {
  Stmt s(db_,
         "SELECT run_id, block_serial, stand, run_started_utc, run_finished_utc, registered_utc,"
         " software_version, config_hash, convention, sigma, g_model, reading_unit, calibration_yaml"
         " FROM registered_run WHERE run_id = ?1");
  s.Bind(1, run_id);
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return std::optional<RegisteredRun>();
  if (rc != SQLITE_ROW) return SqlError(db_, file_ + ": read run " + run_id);
  RegisteredRun r;
  r.run_id = s.Text(0);
  r.block_serial = s.Text(1);
  r.stand = s.Text(2);
  r.run_started_utc = s.Text(3);
  r.run_finished_utc = s.Text(4);
  r.registered_utc = s.Text(5);
  r.software_version = s.Text(6);
  r.config_hash = s.Text(7);
  r.convention = s.Text(8);
  r.sigma = OptionalDouble(s.Double(9));
  r.g_model = s.Double(10);
  r.reading_unit = s.Text(11);
  r.calibration_yaml = s.Text(12);
  Stmt p(db_,
         "SELECT name, unit, estimate, guaranteed_error, a_posteriori_estimate, a_posteriori_half_width"
         " FROM registered_parameter WHERE run_id = ?1 ORDER BY seq");
  p.Bind(1, run_id);
  int prc;
  while ((prc = p.Step()) == SQLITE_ROW) {
    calibration::ParameterValue v;
    v.name = p.Text(0);
    v.unit = p.Text(1);
    v.estimate = p.Double(2);
    v.guaranteed_error = p.Double(3);
    if (!std::isnan(p.Double(4)) || !std::isnan(p.Double(5)))
      v.a_posteriori = calibration::Interval{p.Double(4), p.Double(5)};
    r.parameters.push_back(std::move(v));
  }
  if (prc != SQLITE_DONE) return SqlError(db_, file_ + ": read parameters of run " + run_id);
  return std::optional<RegisteredRun>(std::move(r));
}

Result<RegisterOutcome> BlockRegistry::Register(const RegisteredRun& run) {
  if (run.run_id.empty()) return MakeError(Error::Code::kInvalidArgument, file_ + ": register: the run id is empty");
  if (run.block_serial.empty())
    return MakeError(Error::Code::kInvalidArgument,
                     file_ + ": register run " + run.run_id + ": the block serial is empty");
  if (run.convention != "A1" && run.convention != "A2")
    return MakeError(Error::Code::kInvalidArgument, file_ + ": register run " + run.run_id + ": convention '" +
                                                        run.convention + "', expected A1 or A2");
  for (std::size_t i = 0; i < run.parameters.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (run.parameters[i].name == run.parameters[j].name)
        return MakeError(Error::Code::kInvalidArgument, file_ + ": register run " + run.run_id + ": parameter " +
                                                            run.parameters[i].name + " appears twice");
  const std::string where = file_ + ": register run " + run.run_id;
  Transaction tx(db_);
  if (Status s = tx.Begin(); !s) return MakeError(Error::Code::kIo, where + ": " + s.error().message);
  Result<std::optional<RegisteredRun>> existing = Find(run.run_id);
  if (!existing) return existing.error();
  if (*existing && SameContent(**existing, run)) return RegisterOutcome::kUnchanged;  // nothing written
  const RegisterOutcome outcome = *existing ? RegisterOutcome::kUpdated : RegisterOutcome::kAdded;
  if (*existing) {
    Stmt del(db_, "DELETE FROM registered_run WHERE run_id = ?1");  // parameters cascade
    del.Bind(1, run.run_id);
    if (Status s = del.Run(where + ": replace"); !s) return s.error();
  }
  Stmt ins(db_,
           "INSERT INTO registered_run (run_id, block_serial, stand, run_started_utc, run_finished_utc,"
           " registered_utc, software_version, config_hash, convention, sigma, g_model, reading_unit,"
           " calibration_yaml) VALUES (?1,?2,?3,?4,?5,?6,?7,?8,?9,?10,?11,?12,?13)");
  ins.Bind(1, run.run_id).Bind(2, run.block_serial).Bind(3, run.stand).Bind(4, run.run_started_utc);
  ins.Bind(5, run.run_finished_utc).Bind(6, UtcNowIso8601()).Bind(7, run.software_version);
  ins.Bind(8, run.config_hash).Bind(9, run.convention).Bind(10, run.sigma.value_or(checks::kNaN));
  ins.Bind(11, run.g_model).Bind(12, run.reading_unit).Bind(13, run.calibration_yaml);
  if (Status s = ins.Run(where); !s) return s.error();
  Stmt par(db_,
           "INSERT INTO registered_parameter (run_id, seq, name, unit, estimate, guaranteed_error,"
           " a_posteriori_estimate, a_posteriori_half_width) VALUES (?1,?2,?3,?4,?5,?6,?7,?8)");
  for (std::size_t i = 0; i < run.parameters.size(); ++i) {
    const calibration::ParameterValue& p = run.parameters[i];
    par.Reset();
    par.Bind(1, run.run_id).Bind(2, static_cast<int64_t>(i)).Bind(3, p.name).Bind(4, p.unit);
    par.Bind(5, p.estimate).Bind(6, p.guaranteed_error);
    par.Bind(7, p.a_posteriori ? p.a_posteriori->estimate : checks::kNaN);
    par.Bind(8, p.a_posteriori ? p.a_posteriori->half_width : checks::kNaN);
    if (Status s = par.Run(where + ": parameter " + p.name); !s) return s.error();
  }
  if (Status s = tx.Commit(); !s) return MakeError(Error::Code::kIo, where + ": " + s.error().message);
  return outcome;
}

Result<std::vector<RegisteredRun>> BlockRegistry::Runs(const std::string& block_serial) const {
  Transaction snapshot(db_);  // the list and every run's rows from one snapshot (ended by its destructor)
  if (Status st = snapshot.BeginRead(); !st) return MakeError(Error::Code::kIo, file_ + ": " + st.error().message);
  Stmt s(db_, "SELECT run_id FROM registered_run WHERE block_serial = ?1 ORDER BY run_finished_utc, run_id");
  s.Bind(1, block_serial);
  std::vector<std::string> ids;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) ids.push_back(s.Text(0));
  if (rc != SQLITE_DONE) return SqlError(db_, file_ + ": list runs of block " + block_serial);
  std::vector<RegisteredRun> out;
  for (const std::string& id : ids) {
    Result<std::optional<RegisteredRun>> r = Find(id);
    if (!r) return r.error();
    if (*r) out.push_back(std::move(**r));
  }
  return out;
}

Result<std::vector<std::string>> BlockRegistry::Blocks() const {
  Stmt s(db_, "SELECT DISTINCT block_serial FROM registered_run ORDER BY block_serial");
  std::vector<std::string> out;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) out.push_back(s.Text(0));
  if (rc != SQLITE_DONE) return SqlError(db_, file_ + ": list blocks");
  return out;
}

}  // namespace standcal::store
