#pragma once
// The report's bench-time section (docs/daemon.md §Bench time): what the plan
// predicted before the first move against what the run's attempts took.
#include <optional>
#include <string>

#include "standcal/estimator/plan.hpp"
#include "standcal/report/report.hpp"

namespace standcal::report {

// The report's bench-time section: the plan's prediction (plan.run_time) and
// the run directory's record. Nothing when the plan has no prediction.
std::optional<ReportBenchTime> ReportBenchTimeOf(const estimator::Plan& plan, const std::string& run_dir);

}  // namespace standcal::report
