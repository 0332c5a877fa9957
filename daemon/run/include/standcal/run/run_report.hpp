#pragma once
// Report: a run's files (report.yaml, positions.csv, report.svg,
// report.html, docs/daemon.md §5) written from its store and its
// estimation (run_estimation.hpp). Used at the end of a run, when a run
// stops, on the control socket's `report` command and by `standcal report`.
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "standcal/run/run_estimation.hpp"
#include "standcal/settings/daemon_config.hpp"
#include "standcal/store/run_store.hpp"

namespace standcal::run {

struct ReportOutcome {
  bool ok = false;      // the files were written and hold a complete calibration
  std::string message;  // why not, or the estimation's brief report
  std::string report_dir;
  bool written = false;  // the files were written (also for an incomplete run)
};

// Writes the report files into the run directory. `truth`: the simulated
// stand's true values by target name (SimulatedTruth), empty for hardware.
// The report's state and failure reason are the store's (docs/daemon.md §5:
// the end state is committed first, so report.yaml, the store, the CLI's last
// line and `standcal status` agree); `ending` overrides them only for the one
// report written just before its state is committed — a completed run's,
// which must not be committed without its report.
ReportOutcome BuildReport(const settings::DaemonConfig& config, const store::RunStore& store,
                          const estimator::Plan& plan, const RunEstimation& estimation,
                          const std::vector<std::pair<std::string, double>>& truth,
                          std::optional<store::RunState> ending = std::nullopt);

}  // namespace standcal::run
