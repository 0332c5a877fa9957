// One truth about a run's end (docs/daemon.md §5): the end state is
// committed to the store before report.yaml is written, so the report, the
// store, the CLI's last line and the status agree — for every end state.
#include "runloop_util.hpp"

using namespace runloop;

namespace {

constexpr int kPlanPositions = 52;  // the base configuration's per-target union

ControlCommand Abort(std::string reason) {
  ControlCommand c;
  c.kind = ControlCommandKind::kAbort;
  c.reason = std::move(reason);
  return c;
}

// What each of the four says about the run's end.
void RequireAgreement(const Harness& h, const RunSummary& s, RunState expected, const std::string& reason_part) {
  INFO(s.BriefReport());
  const RunMetadata meta = h.Store().Metadata().value();
  const YAML::Node report = h.Report();
  CHECK(meta.state == expected);
  CHECK(s.state == expected);
  CHECK(report["metadata"]["state"].as<std::string>() == ToString(expected));
  // The CLI's last line starts with the state.
  CHECK(s.BriefReport().rfind(std::string(ToString(expected)) + ": run ", 0) == 0);
  if (expected == RunState::kCompleted) {
    CHECK_FALSE(report["metadata"]["failure_reason"]);
    CHECK(h.status.Get().phase == RunPhase::kCompleted);
    return;
  }
  REQUIRE(report["metadata"]["failure_reason"]);
  CHECK(report["metadata"]["failure_reason"].as<std::string>() == meta.failure_reason);
  CHECK(Contains(meta.failure_reason, reason_part));
  CHECK(Contains(s.message, reason_part));
  const RunPhase phase = h.status.Get().phase;
  if (expected == RunState::kFailed) CHECK(phase == RunPhase::kFailed);
  if (expected == RunState::kAborted) CHECK(phase == RunPhase::kAborted);
  if (expected == RunState::kRunning) CHECK(phase == RunPhase::kStopping);
}

}  // namespace

TEST_CASE("end state completed: report, store, last line and status agree", "[runloop][end-state]") {
  Harness h;
  const RunSummary s = h.Run();
  REQUIRE(s.completed);
  RequireAgreement(h, s, RunState::kCompleted, "");
}

TEST_CASE("end state failed, a position failed its checks: report, store, last line and status agree",
          "[runloop][end-state]") {
  Harness h;
  h.yaml["run"]["max_attempts"] = 1;
  // Saturated channels for 3 s of one dwell from the end of the next move:
  // that position fails, once, and is not measured again.
  Schedule(h.yaml, {{200, "adc_saturate_next_position_ms", 3000}});
  const RunSummary s = h.Run();
  REQUIRE(s.failed_positions >= 1);
  RequireAgreement(h, s, RunState::kFailed, "position(s) failed their checks");
}

TEST_CASE("end state failed, inconsistent data: report, store, last line and status agree", "[runloop][end-state]") {
  Harness h;
  h.yaml["run"]["consistency_remeasure"] = 0;
  Schedule(h.yaml, {{200, "offset_next_position_ug", 500}});
  const RunSummary s = h.Run();
  RequireAgreement(h, s, RunState::kFailed, "inconsistent with sigma");
}

TEST_CASE("end state failed, verification: report, store, last line and status agree", "[runloop][end-state]") {
  Harness h;
  h.yaml["verify"]["positions"] = 4;
  h.on_step = [&h, applied = false](RunStep step, int position) mutable {
    if (step == RunStep::kMove && position >= kPlanPositions && !applied) {
      h.parts.rig->rig().ApplyKnob(115, 2000);  // offset_ug: seen only by the verification positions
      applied = true;
    }
  };
  const RunSummary s = h.Run();
  RequireAgreement(h, s, RunState::kFailed, "verification failed");
}

TEST_CASE("end state aborted: report, store, last line and status agree", "[runloop][end-state]") {
  Harness h;
  h.on_step = [&](RunStep step, int) {
    if (step == RunStep::kSettle && h.Attempts().size() == 5) REQUIRE(h.commands.Push(Abort("block loose")));
  };
  const RunSummary s = h.Run();
  RequireAgreement(h, s, RunState::kAborted, "aborted by the operator: block loose");
}

TEST_CASE("end state running, stopped by a signal to be continued: report, store, last line and status agree",
          "[runloop][end-state]") {
  Harness h;
  h.on_step = [&](RunStep step, int) {
    if (step == RunStep::kSettle && h.Attempts().size() == 5) h.stop = true;
  };
  const RunSummary s = h.Run();
  REQUIRE(s.resumable);
  RequireAgreement(h, s, RunState::kRunning, "stopped by a signal");
}
