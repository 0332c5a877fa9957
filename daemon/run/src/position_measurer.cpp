#include "position_measurer.hpp"
#include "standcal/checks/plausibility_check.hpp"

#include <fmt/format.h>

#include "acquire.hpp"
#include "block_settle.hpp"
#include "move.hpp"
#include "run_stop.hpp"
#include "settle.hpp"
#include "standcal/checks/dwell_checks.hpp"
#include "store_attempt.hpp"

namespace standcal::run {

namespace {

std::string Where(const store::PlannedPosition& p, size_t positions, int attempt) {
  return fmt::format("position {}/{} (alpha {:.4f}°, beta {:.4f}°) attempt {}", p.index + 1, positions, p.alpha_deg,
                     p.beta_deg, attempt);
}

// One attempt; MeasureOnce times it.
Result<bool> MeasureAttempt(RunSession& s, RunProgress& progress, const store::PlannedPosition& p, size_t positions,
                            int attempt) {
  const std::string started = store::UtcNowIso8601();
  const std::string where = Where(p, positions, attempt);
  // A step failed: stop the run, or store the failed attempt to measure it again.
  auto failed = [&](const Error& e) -> Result<bool> {
    if (progress.stopped) return StoppedError(progress);
    switch (e.code) {
      case Error::Code::kCancelled:
        return StopForRequest(s, progress);
      case Error::Code::kNotConnected:
        return SafeStop(s, progress, where + ": " + e.message, StopKind::kResumable);
      case Error::Code::kDeviceFault:
      case Error::Code::kProtocol:  // a reply the description does not allow: no attempt can pass
      case Error::Code::kFatal:     // the controller's error of class fatal
        return SafeStop(s, progress, where + ": " + e.message, StopKind::kFailed);
      default:
        break;
    }
    s.Warn(where + ": " + e.message);
    if (auto st = StoreFailedAttempt(s, p, positions, attempt, started, e.message); !st.ok()) {
      return SafeStop(s, progress, "cannot store a failed attempt: " + st.error().message, StopKind::kFailed);
    }
    progress.report_current = false;
    return false;
  };

  s.Step(RunStep::kMove, p.index);
  s.SetPhase(control::RunPhase::kMoving, where);
  // Each phase's stand time goes to the bench-time record (bench_time.hpp).
  WallTime phase_start = s.clock().Now();
  auto phase_done = [&](planning::BenchPhase phase) {
    progress.bench.Add(phase, s.time().ToStand(s.clock().Since(phase_start)));
    phase_start = s.clock().Now();
  };
  auto moved = MoveWithRecovery(s, {p.alpha_deg, p.beta_deg});
  phase_done(planning::BenchPhase::kMove);
  if (!moved.ok()) {
    // A stand that did not hold the target (stall, creep) is stopped before the attempt is stored.
    if (moved.error().code == Error::Code::kMissedTarget)
      if (auto st = StopAxes(s); !st.ok()) s.Warn("could not command the axes to stop: " + st.error().message);
    return failed(moved.error());
  }
  s.Step(RunStep::kSettle, p.index);
  s.SetPhase(control::RunPhase::kSettling, where);
  auto settled = Settle(s, {p.alpha_deg, p.beta_deg});
  phase_done(planning::BenchPhase::kSettle);
  if (!settled.ok()) return failed(settled.error());
  s.Step(RunStep::kBlockSettle, p.index);
  auto block_settled = SettleBlock(s);
  phase_done(planning::BenchPhase::kBlockSettle);
  if (!block_settled.ok()) return failed(block_settled.error());
  s.Step(RunStep::kAcquire, p.index);
  s.SetPhase(control::RunPhase::kMeasuring, where);
  auto acquired = Acquire(s, StandSeconds(s.config.run.dwell_s), true);
  phase_done(planning::BenchPhase::kDwell);
  if (!acquired.ok()) return failed(acquired.error());
  s.Step(RunStep::kCheck, p.index);
  auto checked = checks::CheckDwell(acquired->series, acquired->timing, s.config.checks,
                                    s.config.run.angle_read_interval_s, s.config.run.dwell_s);
  if (!checked.ok()) return failed(MakeError(Error::Code::kInvalidArgument, checked.error().message));
  checks::PositionCheckResult& check = checked.value();
  // Plausibility before anything is used (frozen, saturated, σ below the
  // dwell's noise, impossible values: plausibility_check.hpp).
  for (std::string& f : checks::CheckPlausibility(
           acquired->series, check,
           checks::MakePlausibilityLimits(s.config.plan, s.config.run.g_model, s.config.checks))) {
    check.passed = false;
    check.failures.push_back(std::move(f));
  }
  s.board.Update([&](control::StatusSnapshot& b) {
    b.alpha_spread_deg = check.alpha.spread;
    b.beta_spread_deg = check.beta.spread;
    b.alpha_trend_deg_s = check.alpha.slope;
    b.beta_trend_deg_s = check.beta.slope;
    for (int k = 0; k < 3; ++k) {
      b.accel_spread[k] = check.accel[k].cut.kept.spread;
      b.accel_trend_per_s[k] = check.accel[k].cut.kept.slope;
    }
    b.dwell_samples = int64_t(acquired->series.accel_t_s.size());
  });
  s.Step(RunStep::kStore, p.index);
  if (auto st = StoreAttempt(s, p, positions, attempt, started, check, acquired->series); !st.ok()) {
    return SafeStop(
        s, progress,
        "cannot store " + where + ": " + st.error().message +
            " — the positions stored before are intact; free space or fix permissions and restart to resume",
        StopKind::kFailed);
  }
  progress.report_current = false;
  std::string line = where + (check.passed ? ": passed" : ": FAILED");
  for (const auto& f : check.failures) line += "; " + f;
  s.Log(check.passed ? store::EventLevel::kInfo : store::EventLevel::kWarning, line);
  return check.passed;
}

}  // namespace

Result<bool> MeasureOnce(RunSession& s, RunProgress& progress, const store::PlannedPosition& p, size_t positions,
                         int attempt) {
  const WallTime start = s.clock().Now();
  Result<bool> outcome = MeasureAttempt(s, progress, p, positions, attempt);
  if (auto st = progress.bench.EndAttempt(s.time().ToStand(s.clock().Since(start))); !st.ok())
    s.Warn(st.error().message);
  return outcome;
}

}  // namespace standcal::run
