#include "run_conclusion.hpp"

#include <fmt/format.h>

#include "standcal/report/simulated_truth.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "console.hpp"
#include "move.hpp"
#include "position_sequencer.hpp"
#include "run_stop.hpp"
#include "standcal/run/run_calibration.hpp"

namespace standcal::run {

namespace {

void LogVerification(RunSession& s, const VerificationResult& v) {
  int passed = 0;
  double worst = 0;
  for (const VerificationPoint& p : v.points) {
    passed += p.pass;
    if (p.bound_norm > 0) worst = std::max(worst, p.residual_norm / p.bound_norm);
  }
  s.Log(v.pass() ? store::EventLevel::kInfo : store::EventLevel::kError,
        fmt::format("verification: {} of {} verification positions inside their bounds (largest |residual| / bound "
                    "{:.2f})",
                    passed, v.expected_positions, worst));
}

// The newest failure reason of a position that never passed (a refused
// move carries the controller's own text), for the run's end message.
std::string LastFailedPositionReason(RunSession& s) {
  auto measured = s.store->MeasuredPositions();
  if (!measured.ok()) return "";
  auto completed = s.store->CompletedPositions();
  for (auto it = measured->rbegin(); it != measured->rend(); ++it) {
    if (it->passed || it->failures.empty()) continue;
    const bool later_passed =
        completed.ok() && std::any_of(completed->begin(), completed->end(),
                                      [&](const store::MeasuredPosition& m) { return m.index == it->index; });
    if (!later_passed) return "position " + std::to_string(it->index + 1) + ": " + it->failures.front();
  }
  return "";
}

}  // namespace

Status Conclude(RunSession& s, const RunPlan& run, RunProgress& progress) {
  s.SetPhase(control::RunPhase::kComputing, "computing estimates");
  const auto truth = report::SimulatedTruth(s.config, s.store->run_dir());
  // Estimates from what the store holds now.
  auto estimate = [&](RunEstimation& estimation) -> Status {
    auto completed = s.store->CompletedPositions();
    if (!completed.ok()) return SafeStop(s, progress, "estimation: " + completed.error().message, StopKind::kFailed);
    s.Step(RunStep::kEstimate, -1);
    estimation =
        EstimateRun(s.config, run.plan, completed.value(), run.planned.size(), progress.remeasured_for_consistency);
    return OkStatus();
  };
  // The report, written once the end state is committed (docs/daemon.md §5):
  // report.yaml then says what the store says. `ending`: a completed run's
  // report, written just before its state is committed.
  auto write_report = [&](const RunEstimation& estimation, std::optional<store::RunState> ending) {
    s.Step(RunStep::kReport, -1);
    ReportOutcome report = BuildReport(s.config, *s.store, run.plan, estimation, truth, ending);
    progress.report_current = report.written;
    if (report.written)
      s.board.Update([&](control::StatusSnapshot& b) { b.last_report_dir = report.report_dir; });
    else if (!ending)
      s.Warn("report: " + report.message);
    return report;
  };
  // Ends the run failed with `reason`, then writes its report.
  auto fail = [&](const std::string& reason, const RunEstimation& estimation) {
    Error stopped = SafeStop(s, progress, reason, StopKind::kFailed);
    (void)write_report(estimation, std::nullopt);
    return stopped;
  };
  RunEstimation estimation;
  if (progress.summary.failed_positions > 0) {
    if (Status st = estimate(estimation); !st.ok()) return st;
    const std::string last = LastFailedPositionReason(s);
    return fail(std::to_string(progress.summary.failed_positions) + " position(s) failed their checks after " +
                    std::to_string(s.config.run.max_attempts) +
                    " attempts; no estimate uses them, so the calibration is incomplete (see report)" +
                    (last.empty() ? "" : "; last: " + last),
                estimation);
  }
  // A measurement the position checks passed can still be wrong (a step of
  // the block's offset between two dwells, a creep the encoders were read
  // too late to see). The consistency test finds it after estimation (with
  // or without the coarse stage); the suspect position is then measured again
  // and the estimates recomputed, up to run.consistency_remeasure times,
  // before the run fails as inconsistent. A contradicted assumption that no
  // measurement explains (the envelope, the a-priori bounds) fails at once.
  for (int round = 0;; ++round) {
    if (Status st = estimate(estimation); !st.ok()) return st;
    if (!estimation.ok()) {
      return fail("estimation: " + estimation.message, estimation);
    }
    const ConsistencyResult& c = estimation.consistency;
    const auto& fine = estimation.result.fine;
    if (c.checked) {
      s.Log(store::EventLevel::kInfo,
            fmt::format("consistency with sigma: sigma_min / sigma = {:.3f} over {} measurements (fine stage: {} "
                        "iterations, linearisation remainder <= {:.2g} sigma)",
                        c.ratio, c.measurements, fine.iterations, fine.remainder_max_sigma));
      s.board.Update([&](control::StatusSnapshot& b) { b.consistency_ratio = c.ratio; });
    }
    const std::string& problem = c.problem;
    if (problem.empty()) break;
    if (!c.remeasurable || round >= s.config.run.consistency_remeasure) {
      return fail(round > 0 ? problem + " (after measuring " + std::to_string(round) + " position(s) again)" : problem,
                  estimation);
    }
    if (Status st = RemeasureForConsistency(s, run, progress, c, round); !st.ok()) return st;
  }
  // The calibration on positions no estimate used (verification.hpp): a
  // residual outside its bound means it cannot be trusted.
  if (const VerificationResult& v = estimation.verification; v.active()) {
    LogVerification(s, v);
    if (!v.pass()) {
      const std::string reason = v.FailureReason();
      Error stopped = fail(reason, estimation);
      PrintVerification(s, v);
      return stopped;
    }
  }
  // An accuracy-driven run delivers what was asked or is not a success: the
  // guaranteed errors computed from the data (reached angles, remainder) must
  // meet every requirement, not only the prediction that chose the run.
  if (run.accuracy) {
    std::string missed;
    for (const planning::AccuracyRequirement& r : run.accuracy->requirements)
      for (const auto& e : estimation.result.parameters)
        if (e.name == r.name && !(e.guaranteed_error.value_or(INFINITY) <= r.required)) {
          missed += fmt::format("{}{} {:.3g} > required {:.3g}", missed.empty() ? "" : "; ", r.name,
                                e.guaranteed_error.value_or(INFINITY), r.required);
        }
    if (!missed.empty()) {
      const std::string why = "accuracy: the guaranteed errors computed from the data miss the requirement: " + missed;
      return fail(why, estimation);
    }
  }
  if (auto st = StopAxes(s); !st.ok()) s.Warn("could not command the axes to stop: " + st.error().message);
  // A completed run's report comes first, saying "completed": a run is not
  // committed as completed without it (its files are the deliverable).
  const ReportOutcome report = write_report(estimation, store::RunState::kCompleted);
  if (!report.written) {
    return fail(report.message, estimation);
  }
  if (auto st = s.store->MarkState(store::RunState::kCompleted); !st.ok()) {
    // Completed in this process but not on record: a restart would measure
    // nothing new and conclude again, so the run is not reported as done —
    // and its report is written again with the store's state.
    Error stopped =
        SafeStop(s, progress,
                 "cannot mark the run completed in the store (" + st.error().message + ") — start again to conclude it",
                 StopKind::kResumable);
    (void)write_report(estimation, std::nullopt);
    return stopped;
  }
  s.Log(store::EventLevel::kInfo, "completed; report in " + report.report_dir);
  // The deliverable: calibration.yaml and the block's history entry. A
  // failure here loses nothing (`standcal calibration RUN_DIR` writes it
  // again from the store) and does not undo the completed calibration.
  std::string calibration_line;
  if (auto meta = s.store->Metadata(); meta.ok()) {
    auto written = WriteRunCalibration(s.config, meta.value(), estimation.result.parameters, s.store->run_dir(),
                                       s.context.data_dir);
    if (written.ok()) {
      calibration_line = "Calibration: " + written->file + "; block history: " + written->registry_file + " (" +
                         ToString(written->registered) + ")";
      s.Log(store::EventLevel::kInfo, calibration_line);
    } else
      s.Warn("the calibration file was not written (" + written.error().message + "); `standcal calibration " +
             s.store->run_dir() + "` writes it from the store");
  } else {
    s.Warn("the calibration file was not written (" + meta.error().message + ")");
  }
  progress.summary.completed = true;
  progress.summary.state = store::RunState::kCompleted;
  progress.summary.message = "report in " + report.report_dir;
  s.SetPhase(control::RunPhase::kCompleted, "completed");
  PrintEstimates(s, estimation.result, truth, report.report_dir);
  if (estimation.verification.active()) PrintVerification(s, estimation.verification);
  if (!calibration_line.empty()) s.Print("{}\n", calibration_line);
  return OkStatus();
}

}  // namespace standcal::run
