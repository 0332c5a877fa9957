#pragma once
// The durable record of one calibration run: DIR/<run-id>/run.sqlite.
//
// SQLite in WAL mode with synchronous=FULL: each measured position is committed
// in one transaction, so after a power cut the file holds every position whose
// StorePosition returned ok, and none half-written. A restarted daemon finds the
// unfinished run (FindUnfinishedRun) and measures only what is still pending.
//
// Nothing here throws; every operation returns a Status or Result. A store file
// that is missing, corrupt or not a standcal store is an error, never silently
// replaced: Create refuses to touch an existing file.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "standcal/checks/position_checks.hpp"
#include "standcal/common/result.hpp"
#include "standcal/settings/store_options.hpp"

struct sqlite3;

namespace standcal::store {

enum class RunState { kRunning, kPaused, kCompleted, kFailed, kAborted };
const char* ToString(RunState state);  // "running", "paused", …
std::optional<RunState> RunStateFromString(const std::string& text);
// Running or paused: the run should be resumed after a restart.
inline bool IsUnfinished(RunState s) { return s == RunState::kRunning || s == RunState::kPaused; }

enum class EventLevel { kDebug, kInfo, kWarning, kError };
const char* ToString(EventLevel level);  // "debug", "info", "warning", "error"

// The current UTC time as ISO 8601 with milliseconds, e.g. 2024-05-01T10:15:30.123Z.
std::string UtcNowIso8601();
// A new run id: UTC time plus random suffix, e.g. 20240501T101530Z-3fa2. Safe
// as a directory name.
std::string MakeRunId();

struct NewRun {
  std::string run_id;  // empty: MakeRunId()
  std::string config_text;
  std::string software_version;
  std::string block_serial;
  std::string stand;
};

struct RunMetadata {
  std::string run_id;
  std::string created_utc;
  std::string updated_utc;
  std::string config_text;
  std::string config_hash;  // SHA-256 hex of config_text
  std::string software_version;
  std::string block_serial;
  std::string stand;
  RunState state = RunState::kRunning;
  std::string failure_reason;  // for failed/aborted
};

struct PlannedPosition {
  int index = 0;  // 0-based, the plan's order
  double alpha_deg = 0;
  double beta_deg = 0;
};

struct StoredSeriesStats {
  double mean = checks::kNaN, spread = checks::kNaN, trend_per_s = checks::kNaN, trend_stderr = checks::kNaN;
  int64_t samples = 0;
};

struct StoredAccel {
  StoredSeriesStats kept;     // after the transient cut: what the calibration uses
  int64_t samples_total = 0;  // in the whole dwell
  double transient_cut_s = checks::kNaN;
  bool reliable_interval_found = false;
};

struct MeasuredPosition {
  int index = 0;
  int attempt = 1;  // 1 = first measurement of this index
  double planned_alpha_deg = 0, planned_beta_deg = 0;
  double reached_alpha_deg = checks::kNaN, reached_beta_deg = checks::kNaN;  // the encoder after the move
  StoredSeriesStats alpha, beta;                                             // dwell angle statistics (deg, deg/s)
  std::array<StoredAccel, checks::kNumAccelerometers> accel;
  double temperature_mean_c = checks::kNaN;
  bool passed = false;
  std::vector<std::string> failures;  // check failure reasons, one line each
  std::string started_utc, finished_utc;
};

// Fills a record from a check result (the usual way to make one).
MeasuredPosition MakeMeasuredPosition(const PlannedPosition& planned, int attempt, const drivers::AnglePair& reached,
                                      const checks::PositionCheckResult& checked, std::string started_utc,
                                      std::string finished_utc);

struct StoredEvent {
  int64_t id = 0;
  std::string time_utc;
  EventLevel level = EventLevel::kInfo;
  std::string text;
};

class RunStore {
 public:
  enum class Mode { kReadWrite, kReadOnly };

  // Creates DIR/<run-id>/run.sqlite with the run row (state running) and the
  // plan. Fails if the directory already holds a store (never overwrites).
  static Result<RunStore> Create(const settings::RunStoreOptions& options, const NewRun& run,
                                 const std::vector<PlannedPosition>& plan);
  // Opens an existing store: `path` is the run directory or the run.sqlite file.
  // Checks it is a standcal store of a known schema version and passes
  // PRAGMA quick_check; anything else is an error naming the file.
  static Result<RunStore> Open(const std::string& path, Mode mode = Mode::kReadWrite, int busy_timeout_ms = 5000);

  RunStore(RunStore&& other) noexcept;
  RunStore& operator=(RunStore&& other) noexcept;
  RunStore(const RunStore&) = delete;
  RunStore& operator=(const RunStore&) = delete;
  ~RunStore();

  const std::string& file() const { return file_; }        // …/run.sqlite
  const std::string& run_dir() const { return run_dir_; }  // …/<run-id>

  Result<RunMetadata> Metadata() const;
  Result<std::vector<PlannedPosition>> Plan() const;

  // One transaction: the position record and, if `raw` is given, its raw
  // samples (the run loop passes them when store.store_raw_samples is set).
  // (index, attempt) must be new and index must be in the plan; on any error
  // nothing of this position is stored.
  Status StorePosition(const MeasuredPosition& position, const checks::PositionSeries* raw = nullptr);
  // Every stored attempt, ordered by index then attempt.
  Result<std::vector<MeasuredPosition>> MeasuredPositions() const;
  // Per planned index, the latest attempt that passed its checks; index order.
  Result<std::vector<MeasuredPosition>> CompletedPositions() const;
  // Planned positions without a passing attempt, in plan order (what a resumed
  // run still has to measure).
  Result<std::vector<PlannedPosition>> PendingPositions() const;
  // Attempts stored so far for `index` (0 if none); the next attempt is this + 1.
  Result<int> AttemptCount(int index) const;
  // Raw samples of one attempt (empty series if none were stored).
  Result<checks::PositionSeries> RawSamples(int index, int attempt) const;

  Status MarkState(RunState state, const std::string& reason = "");
  Status AddEvent(EventLevel level, const std::string& text);
  Result<std::vector<StoredEvent>> Events() const;

  // PRAGMA integrity_check: ok, or kIo with SQLite's findings.
  Status IntegrityCheck() const;

 private:
  RunStore(sqlite3* db, std::string file, std::string run_dir);
  sqlite3* db_ = nullptr;
  std::string file_;
  std::string run_dir_;
};

// The run directory (DIR/<run-id>) of the newest run in `data_dir` whose state
// is running or paused, or nullopt if there is none. A run directory whose store
// cannot be opened is an error (kIo, naming it): an operator must look at it,
// because resuming a different run or starting a new one over it would lose
// data. A missing data_dir means no runs (nullopt).
Result<std::optional<std::string>> FindUnfinishedRun(const std::string& data_dir);

}  // namespace standcal::store
