#include "run_conclusion.hpp"

#include <cstdio>

#include "console.hpp"
#include "move.hpp"
#include "position_sequencer.hpp"
#include "run_stop.hpp"

namespace standcal::daemon {

void Conclude(RunSession& s) {
  s.SetPhase(RunPhase::kComputing, "computing estimates");
  const auto truth = SimulatedTruth(s.config, s.store->run_dir());
  // Estimates and report from what the store holds now.
  auto estimate_and_report = [&](RunEstimation& estimation, ReportOutcome& report) -> bool {
    auto completed = s.store->CompletedPositions();
    if (!completed.ok()) {
      SafeStop(s, "estimation: " + completed.error().message, StopKind::kFailed);
      return false;
    }
    s.Step(RunStep::kEstimate, -1);
    estimation = EstimateRun(s.config, s.plan, completed.value(), s.planned.size(), s.remeasured_for_consistency);
    s.Step(RunStep::kReport, -1);
    report = BuildReport(s.config, *s.store, estimation, truth);
    s.report_current = report.written;
    if (report.written) s.board.Update([&](StatusSnapshot& b) { b.last_report_dir = report.report_dir; });
    return true;
  };
  RunEstimation estimation;
  ReportOutcome report;
  if (s.summary.failed_positions > 0) {
    if (!estimate_and_report(estimation, report)) return;
    SafeStop(s, std::to_string(s.summary.failed_positions) + " position(s) failed their checks after " +
                    std::to_string(s.config.run.max_attempts) +
                    " attempts; no estimate uses them, so the calibration is incomplete (see report)",
             StopKind::kFailed);
    return;
  }
  // A measurement the position checks passed can still be wrong (a step of
  // the block's offset between two dwells, a creep the encoders were read
  // too late to see). The consistency check finds it after estimation; the
  // suspect position is then measured again and the estimates recomputed,
  // up to run.consistency_remeasure times, before the run fails as
  // inconsistent.
  for (int round = 0;; ++round) {
    if (!estimate_and_report(estimation, report)) return;
    if (!report.ok) {
      SafeStop(s, "estimation: " + report.message, StopKind::kFailed);
      return;
    }
    const ConsistencyResult& c = estimation.consistency;
    if (c.checked) {
      char line[300];
      std::snprintf(line, sizeof line, "consistency with sigma: the largest residual is %.3f of the most it can be (%s)",
                    c.worst_ratio, c.worst.c_str());
      s.Log(EventLevel::kInfo, line);
    }
    const std::string problem = c.Problem(s.config.plan.sigma.value_or(0));
    if (problem.empty()) break;
    if (round >= s.config.run.consistency_remeasure) {
      SafeStop(s, problem, StopKind::kFailed);
      if (auto st = MarkReportFailed(report.report_dir, problem); !st.ok()) s.Warn(st.error().message);
      return;
    }
    if (!RemeasureForConsistency(s, c, round)) return;
  }
  if (auto st = StopAxes(s); !st.ok()) s.Warn("could not command the axes to stop: " + st.error().message);
  if (auto st = s.store->MarkState(RunState::kCompleted); !st.ok()) {
    // Completed in this process but not on record: a restart would measure
    // nothing new and conclude again, so the run is not reported as done.
    SafeStop(s, "cannot mark the run completed in the store (" + st.error().message +
                    "); the report is in " + report.report_dir + " — start again to conclude it",
             StopKind::kResumable);
    return;
  }
  s.Log(EventLevel::kInfo, "completed; report in " + report.report_dir);
  s.summary.completed = true;
  s.summary.state = RunState::kCompleted;
  s.summary.message = "report in " + report.report_dir;
  s.SetPhase(RunPhase::kCompleted, "completed");
  PrintEstimates(s, estimation.result.parameters, truth, estimation.result.summary.coarse_applied, report.report_dir);
}

}  // namespace standcal::daemon
