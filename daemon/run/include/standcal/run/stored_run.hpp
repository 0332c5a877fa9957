#pragma once
// A stored run estimated again: what `standcal report` and `standcal
// calibration` both do with a run directory. The configuration stored with
// the run, its plan.yaml and its completed positions go through the same
// EstimateRun as the run loop (run_estimation.hpp), and the report files are
// rewritten from the result (run_report.hpp). Nothing measured is changed.
#include <string>

#include "standcal/common/result.hpp"
#include "standcal/estimator/plan.hpp"
#include "standcal/run/run_estimation.hpp"
#include "standcal/run/run_report.hpp"
#include "standcal/settings/daemon_config.hpp"
#include "standcal/store/run_store.hpp"

namespace standcal::run {

struct StoredRunEstimate {
  settings::DaemonConfig config;  // as stored with the run
  estimator::Plan plan;           // the run's plan.yaml
  RunEstimation estimation;
  ReportOutcome report;  // the rewritten report files
};

// Never throws: a stored configuration or plan file that no longer loads is
// an error naming the file and key.
[[nodiscard]] Result<StoredRunEstimate> EstimateStoredRun(const store::RunStore& store, const store::RunMetadata& meta,
                                                          const std::string& run_dir);

}  // namespace standcal::run
