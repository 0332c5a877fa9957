// `standcal calibration RUN_DIR`: write a completed run's calibration.yaml
// again from its store and register the run in the data directory's block
// history (docs/calibration.md §5).
#include <cstdio>
#include <filesystem>

#include "cli.hpp"
#include "command_line.hpp"
#include "standcal/planning/accuracy_record.hpp"
#include "standcal/run/run.hpp"
#include "standcal/run/run_calibration.hpp"
#include "standcal/run/run_estimation.hpp"
#include "standcal/run/run_report.hpp"
#include "standcal/run/stored_run.hpp"

namespace standcal::cli {

namespace fs = std::filesystem;

int CalibrationCommand(const std::vector<std::string>& args) {
  if (args.size() != 1 || args[0].empty())
    return UsageError("calibration", args.size() < 2 ? "give the run directory"
                                                     : "unexpected arguments starting at '" + args[1] + "'");
  // Without a trailing separator, so that the parent is the data directory.
  fs::path run_path = fs::path(args[0]).lexically_normal();
  if (!run_path.has_filename()) run_path = run_path.parent_path();
  const std::string dir = run_path.string();
  auto store = store::RunStore::Open(dir, store::RunStore::Mode::kReadOnly);
  if (!store.ok()) {
    std::fprintf(stderr, "standcal calibration: %s\n", store.error().message.c_str());
    return run::kExitFailed;
  }
  auto meta = store->Metadata();
  if (!meta.ok()) {
    std::fprintf(stderr, "standcal calibration: %s\n", meta.error().message.c_str());
    return run::kExitFailed;
  }
  if (meta->state != store::RunState::kCompleted) {
    // Only a completed run passed every check, including the consistency of
    // its residuals with σ: anything else is no calibration to deliver.
    std::fprintf(stderr, "standcal calibration: run %s is %s%s; a calibration is written only for a completed run\n",
                 meta->run_id.c_str(), ToString(meta->state),
                 meta->failure_reason.empty() ? "" : (" (" + meta->failure_reason + ")").c_str());
    return run::kExitFailed;
  }
  // The estimates exactly as `standcal report` computes them (the report is rewritten too).
  auto stored = run::EstimateStoredRun(store.value(), meta.value(), dir);
  if (!stored.ok()) {
    std::fprintf(stderr, "standcal calibration: %s\n", stored.error().message.c_str());
    return run::kExitFailed;
  }
  const run::ReportOutcome& r = stored->report;
  const run::RunEstimation& estimation = stored->estimation;
  if (!r.ok || !estimation.consistency.consistent()) {
    std::fprintf(stderr, "standcal calibration: %s\n", (r.ok ? estimation.consistency.problem : r.message).c_str());
    return run::kExitFailed;
  }
  const std::string data_dir = fs::absolute(run_path).lexically_normal().parent_path().string();
  auto written = run::WriteRunCalibration(stored->config, meta.value(), estimation.result.parameters, dir, data_dir);
  if (!written.ok()) {
    std::fprintf(stderr, "standcal calibration: %s\n", written.error().message.c_str());
    return run::kExitFailed;
  }
  std::printf("%s\ncalibration: %s\nblock history: %s (run %s)\n", r.message.c_str(), written->file.c_str(),
              written->registry_file.c_str(), ToString(written->registered));
  return run::kExitOk;
}

}  // namespace standcal::cli
