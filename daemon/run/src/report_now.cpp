#include "report_now.hpp"

#include "standcal/report/simulated_truth.hpp"

namespace standcal::run {

std::string WriteReportNow(RunSession& s, const RunPlan& run) {
  auto completed = s.store->CompletedPositions();
  if (!completed.ok()) {
    s.Warn("report: " + completed.error().message);
    return "";
  }
  s.Step(RunStep::kReport, -1);
  const RunEstimation estimation =
      EstimateRun(s.config, run.plan, completed.value(), run.planned.size(), s.remeasured_for_consistency);
  const ReportOutcome r =
      BuildReport(s.config, *s.store, run.plan, estimation, report::SimulatedTruth(s.config, s.store->run_dir()));
  if (!r.written) {
    s.Warn("report: " + r.message);
    return "";
  }
  s.report_current = true;
  s.board.Update([&](control::StatusSnapshot& b) { b.last_report_dir = r.report_dir; });
  return r.report_dir;
}

}  // namespace standcal::run
