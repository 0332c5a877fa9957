#include "position_sequencer.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "position_measurer.hpp"
#include "run_control.hpp"
#include "run_stop.hpp"

namespace standcal::run {

namespace {

enum class Attempts { kPassed, kFailed, kStop };

std::string LastFailureOf(RunSession& s, int index) {
  auto measured = s.store->MeasuredPositions();
  if (!measured.ok()) return "unknown";
  for (auto it = measured->rbegin(); it != measured->rend(); ++it)
    if (it->index == index && !it->failures.empty()) return it->failures.front();
  return "unknown";
}

// Measures `p` (shown as position `shown` of the plan) until an attempt
// passes or `attempt` reaches `limit`; `attempt` is the number of the last one.
Attempts AttemptUntilPassed(RunSession& s, const RunPlan& run, RunProgress& progress, const store::PlannedPosition& p,
                            int shown, int& attempt, int limit) {
  while (attempt < limit) {
    if (!HandleCommands(s, run, progress).ok()) return Attempts::kStop;
    ++attempt;
    s.board.Update([&](control::StatusSnapshot& b) {
      b.position = shown;
      b.attempt = attempt;
      b.planned_alpha_deg = p.alpha_deg;
      b.planned_beta_deg = p.beta_deg;
    });
    const Result<bool> passed = MeasureOnce(s, progress, p, run.planned.size(), attempt);
    if (progress.stopped || !passed.ok()) return Attempts::kStop;
    if (passed.value()) return Attempts::kPassed;
  }
  return Attempts::kFailed;
}

}  // namespace

Status MeasureAllPositions(RunSession& s, const RunPlan& run, RunProgress& progress) {
  WallClock& clock = s.clock();
  const WallTime loop_start = clock.Now();
  const settings::RunOptions& r = s.config.run;
  int measured_here = 0;
  const int rounds = r.remeasure_failed_at_end ? 2 : 1;
  for (int round = 0; round < rounds; ++round) {
    const bool last_round = round + 1 == rounds;
    const int attempt_limit = r.max_attempts * (round + 1);
    bool any_left = false;
    int consecutive_failed = 0;
    for (size_t i = 0; i < run.planned.size(); ++i) {
      const store::PlannedPosition& p = run.planned[i];
      auto attempts = s.store->AttemptCount(p.index);
      auto completed = s.store->CompletedPositions();
      if (!attempts.ok() || !completed.ok()) {
        return SafeStop(s, progress,
                        "store unreadable: " + (!attempts.ok() ? attempts.error().message : completed.error().message),
                        StopKind::kFailed);
      }
      if (std::any_of(completed->begin(), completed->end(),
                      [&](const store::MeasuredPosition& m) { return m.index == p.index; }))
        continue;
      int attempt = attempts.value();
      if (round > 0 && attempt < attempt_limit)
        s.Log(store::EventLevel::kInfo,
              "position " + std::to_string(p.index + 1) + ": measured again at the end of the run");
      const Attempts result = AttemptUntilPassed(s, run, progress, p, int(i) + 1, attempt, attempt_limit);
      if (result == Attempts::kStop) return StoppedError(progress);
      const bool passed = result == Attempts::kPassed;
      if (passed) {
        if (attempt > 1) ++progress.summary.remeasured;
        ++progress.summary.positions_measured_now;
        ++measured_here;
        consecutive_failed = 0;
      } else {
        ++consecutive_failed;
        if (last_round) {
          if (attempt > 1) ++progress.summary.remeasured;
          ++progress.summary.failed_positions;
          s.Log(store::EventLevel::kError, "position " + std::to_string(p.index + 1) + " failed its checks " +
                                               std::to_string(attempt) + " times; it is reported, not used");
        } else {
          any_left = true;
          s.Warn("position " + std::to_string(p.index + 1) + " failed its checks " + std::to_string(attempt) +
                 " times; it is measured again at the end");
        }
        if (r.max_consecutive_failed > 0 && consecutive_failed >= r.max_consecutive_failed) {
          return SafeStop(s, progress,
                          std::to_string(consecutive_failed) + " positions in a row failed their checks " +
                              std::to_string(r.max_attempts) + " times each (last: " + LastFailureOf(s, p.index) +
                              "); the stand or block is not fit to measure, so the run stops instead of using bench "
                              "time (run.max_consecutive_failed)",
                          StopKind::kFailed);
        }
      }
      const double per_position = clock.Since(loop_start).count() / std::max(measured_here, 1);
      s.board.Update([&](control::StatusSnapshot& b) {
        b.positions_done += passed ? 1 : 0;
        b.eta_s = per_position * double(run.planned.size() - i - 1);
      });
    }
    if (!any_left) break;
  }
  return OkStatus();
}

Status RemeasureForConsistency(RunSession& s, const RunPlan& run, RunProgress& progress, const ConsistencyResult& c,
                               int round) {
  const auto it = std::find_if(run.planned.begin(), run.planned.end(),
                               [&](const store::PlannedPosition& p) { return p.index == c.suspect_index; });
  if (it == run.planned.end()) {
    return SafeStop(s, progress, c.problem + "; every position that could explain it was measured again already",
                    StopKind::kFailed);
  }
  progress.remeasured_for_consistency.insert(it->index);
  const std::string why = c.suspect_deletion_residual > 0
                              ? fmt::format("; the other positions predict it worst: deletion residual {:.1f} sigma",
                                            c.suspect_deletion_residual)
                              : "";
  s.Warn(c.problem + ": measuring position " + std::to_string(it->index + 1) + " again" + why + " (" +
         std::to_string(round + 1) + " of run.consistency_remeasure " +
         std::to_string(s.config.run.consistency_remeasure) + ")");
  auto attempts = s.store->AttemptCount(it->index);
  if (!attempts.ok()) {
    return SafeStop(s, progress, "store unreadable: " + attempts.error().message, StopKind::kFailed);
  }
  int attempt = attempts.value();
  const Attempts result = AttemptUntilPassed(s, run, progress, *it, int(it - run.planned.begin()) + 1, attempt,
                                             attempt + s.config.run.max_attempts);
  if (result == Attempts::kStop) return StoppedError(progress);
  if (result == Attempts::kPassed) {
    ++progress.summary.remeasured;
    return OkStatus();
  }
  return SafeStop(s, progress,
                  c.problem + "; position " + std::to_string(it->index + 1) +
                      ", measured again for that, failed its checks " + std::to_string(s.config.run.max_attempts) +
                      " times (last: " + LastFailureOf(s, it->index) + ")",
                  StopKind::kFailed);
}

}  // namespace standcal::run
