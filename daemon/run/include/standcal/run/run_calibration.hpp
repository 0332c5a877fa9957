#pragma once
// A completed run's calibration: calibration.yaml in the run directory
// (standcal::calibration, docs/calibration.md) and the run's entry in the
// data directory's block history (block_registry.hpp).
//
// At the end of a completed run (after the consistency check passed and the
// run is marked completed), and in `standcal calibration RUN_DIR`:
//
//     auto written = WriteRunCalibration(config, store.Metadata().value(), outcome.estimates,
//                                        store.run_dir(), data_dir);
//
// Both steps are idempotent: the file is rewritten atomically, the registry
// entry is added once (and replaced if the estimates changed).
#include <string>
#include <vector>

#include "standcal/calibration/calibration.hpp"
#include "standcal/estimator/estimates.hpp"
#include "standcal/run/run.hpp"
#include "standcal/store/block_registry.hpp"
#include "standcal/store/run_store.hpp"

namespace standcal::run {

inline constexpr const char* kCalibrationFileName = "calibration.yaml";

// The writer's input from the run's configuration (ĝ = run.g_model, the
// block's unit and counts scale, convention, σ), the store's metadata (the
// run's date = its last update, i.e. when it was marked completed) and the
// estimator's results (names, units, estimates, guaranteed errors).
calibration::CalibrationInput CalibrationInputForRun(const settings::DaemonConfig& config,
                                                     const store::RunMetadata& meta,
                                                     const std::vector<estimator::ParameterEstimate>& estimates);

struct RunCalibrationOutcome {
  std::string file;  // …/<run-id>/calibration.yaml
  store::RegisterOutcome registered = store::RegisterOutcome::kAdded;
  std::string registry_file;  // DIR/block_history.sqlite
};

// Builds the calibration, writes `run_dir`/calibration.yaml and registers the
// run in `data_dir`'s block history. Nothing is written when the estimates do
// not make a calibration (a missing parameter or bound: the message says which).
Result<RunCalibrationOutcome> WriteRunCalibration(const settings::DaemonConfig& config, const store::RunMetadata& meta,
                                                  const std::vector<estimator::ParameterEstimate>& estimates,
                                                  const std::string& run_dir, const std::string& data_dir);

}  // namespace standcal::run
