#include "report_now.hpp"

#include "standcal/report/simulated_truth.hpp"

namespace standcal::run {

Result<std::string> WriteReportNow(RunSession& s, const RunPlan& run, const std::set<int>& remeasured_for_consistency) {
  auto completed = s.store->CompletedPositions();
  if (!completed.ok()) return MakeError(completed.error().code, "report: " + completed.error().message);
  s.Step(RunStep::kReport, -1);
  const RunEstimation estimation =
      EstimateRun(s.config, run.plan, completed.value(), run.planned.size(), remeasured_for_consistency);
  const ReportOutcome r =
      BuildReport(s.config, *s.store, run.plan, estimation, report::SimulatedTruth(s.config, s.store->run_dir()));
  if (!r.written) return MakeError(Error::Code::kIo, "report: " + r.message);
  s.board.Update([&](control::StatusSnapshot& b) { b.last_report_dir = r.report_dir; });
  return r.report_dir;
}

}  // namespace standcal::run
