#pragma once
// The blocks' history: DIR/block_history.sqlite, one registry per data
// directory (DIR = store.data_dir, next to the run directories), holding one
// entry per completed run — block serial, run id, dates, and every estimated
// parameter with its guaranteed error and a-posteriori interval — so that
// `standcal history` can show a block's calibrations over time and flag runs
// that disagree (block_history.hpp).
//
// Contract (like the run store's, run_store.hpp):
// - SQLite, journal_mode=WAL, synchronous=FULL, foreign_keys=ON,
//   application_id 'STCH', user_version 1. Tables: `registered_run` (run_id
//   primary key, block_serial, stand, run_started_utc, run_finished_utc,
//   registered_utc, software_version, config_hash, convention, sigma,
//   g_model, reading_unit, calibration_yaml = the calibration file's text),
//   `registered_parameter` (run_id, name, unit, estimate, guaranteed_error,
//   a_posteriori_estimate, a_posteriori_half_width; NULL = no interval).
// - `Register` is one BEGIN IMMEDIATE … COMMIT: a run's entry and all its
//   parameters, or nothing. It is idempotent: registering the same run again
//   with the same content changes nothing (kUnchanged); with other content
//   (the calibration recomputed by newer software, say) the entry is replaced
//   in the same transaction (kUpdated). A run is never registered twice.
// - `Open(kReadWrite)` creates the file if it is missing; an existing file
//   that is not SQLite, is SQLite but not ours, has another schema version or
//   fails PRAGMA quick_check is an error naming the file, never replaced.
//   `Open(kReadOnly)` never creates: a missing registry is an error saying
//   that no run has been registered in DIR.
// - Nothing here throws; one registry object is one connection for one thread.
#include <optional>
#include <string>
#include <vector>

#include "standcal/calibration/calibration.hpp"
#include "standcal/common/result.hpp"

struct sqlite3;

namespace standcal::store {

inline constexpr const char* kBlockRegistryFileName = "block_history.sqlite";

// One registered run: what `standcal history` shows.
struct RegisteredRun {
  std::string run_id;
  std::string block_serial;
  std::string stand;
  std::string run_started_utc;
  std::string run_finished_utc;  // the run's date in the history
  std::string registered_utc;    // filled by Register
  std::string software_version;
  std::string config_hash;
  std::string convention;  // A1 | A2
  std::optional<double> sigma;
  double g_model = 0;
  std::string reading_unit;
  std::string calibration_yaml;  // the calibration file's text (empty if not kept)
  std::vector<calibration::ParameterValue> parameters;
};

// The registry entry of a calibration (its metadata and all 18 parameters).
RegisteredRun RegisteredRunFromCalibration(const calibration::Calibration& c, std::string calibration_yaml);

enum class RegisterOutcome { kAdded, kUnchanged, kUpdated };
const char* ToString(RegisterOutcome outcome);  // "added", "unchanged", "updated"

class BlockRegistry {
 public:
  enum class Mode { kReadWrite, kReadOnly };

  // `data_dir` is DIR; the registry is DIR/block_history.sqlite.
  static Result<BlockRegistry> Open(const std::string& data_dir, Mode mode, int busy_timeout_ms = 5000);

  BlockRegistry(BlockRegistry&& other) noexcept;
  BlockRegistry& operator=(BlockRegistry&& other) noexcept;
  BlockRegistry(const BlockRegistry&) = delete;
  BlockRegistry& operator=(const BlockRegistry&) = delete;
  ~BlockRegistry();

  const std::string& file() const { return file_; }

  // Needs a run id and a block serial; parameter names must be unique.
  Result<RegisterOutcome> Register(const RegisteredRun& run);
  // The runs of one block, oldest first (by run_finished_utc, then run_id).
  Result<std::vector<RegisteredRun>> Runs(const std::string& block_serial) const;
  // Every block serial with at least one run, sorted.
  Result<std::vector<std::string>> Blocks() const;

 private:
  BlockRegistry(sqlite3* db, std::string file);
  Result<std::optional<RegisteredRun>> Find(const std::string& run_id) const;
  sqlite3* db_ = nullptr;
  std::string file_;
};

}  // namespace standcal::store
