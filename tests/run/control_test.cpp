// Operator commands and signals (docs/daemon.md §3, §6).
#include "runloop_util.hpp"
#include "standcal/sim/stand.hpp"

using namespace runloop;

namespace {
ControlCommand Command(ControlCommandKind kind, std::string reason = "") {
  ControlCommand c;
  c.kind = kind;
  c.reason = std::move(reason);
  return c;
}
// The n-th planned position (0-based, in the stored order).
int Planned(const Harness& h, size_t n) { return h.Store().Plan().value()[n].index; }
}  // namespace

TEST_CASE("pause stops the axes and marks the run paused between positions, resume continues it",
          "[runloop][control]") {
  Harness h;
  bool paused_seen = false, resumed = false;
  size_t stored_at_pause = 0;
  double paused_at = 0;
  h.on_step = [&](RunStep step, int) {
    if (step == RunStep::kMove && h.runs == 1 && !paused_seen && h.Attempts().size() == 3)
      REQUIRE(h.commands.Push(Command(ControlCommandKind::kPause, "checking the fixture")));
  };
  h.on_hardware = [&](FakeHardware& parts) {
    parts.clock->OnAdvance([&, clock = parts.clock.get(), rig = parts.rig.get()](WallTime) {
      if (resumed || h.status.Get().phase != RunPhase::kPaused) return;
      if (!paused_seen) {
        paused_seen = true;
        paused_at = clock->Elapsed().count();
        stored_at_pause = h.Attempts().size();
        CHECK(h.Store().Metadata()->state == RunState::kPaused);
        return;
      }
      // While paused: nothing is measured and the axes stand still.
      CHECK(h.Attempts().size() == stored_at_pause);
      CHECK_FALSE(rig->rig().stand().Moving());
      if (clock->Elapsed().count() > paused_at + 60) {
        resumed = true;
        REQUIRE(h.commands.Push(Command(ControlCommandKind::kResume)));
      }
    });
  };
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(paused_seen);
  REQUIRE(s.completed);
  CHECK(stored_at_pause == 4);  // the position being measured when the pause came was finished first
  CHECK(h.EventsWith("paused by the operator: checking the fixture").size() == 1);
  CHECK(h.EventsWith("resumed by the operator").size() == 1);
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}

TEST_CASE("abort with a reason stops at once, mid-dwell, the attempt in progress is dropped and the reason kept",
          "[runloop][control]") {
  Harness h;
  int aborted_index = -1;
  h.on_hardware = [&](FakeHardware& parts) {
    parts.clock->OnAdvance([&, clock = parts.clock.get()](WallTime) {
      // Half-way through a dwell of the fifth position.
      if (aborted_index < 0 && h.status.Get().phase == RunPhase::kMeasuring && h.Attempts().size() == 4 &&
          clock->Elapsed().count() > 0) {
        aborted_index = Planned(h, 4);
        REQUIRE(h.commands.Push(Command(ControlCommandKind::kAbort, "block loose")));
      }
    });
  };
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(aborted_index >= 0);
  CHECK(s.state == RunState::kAborted);
  CHECK(s.message == "aborted by the operator: block loose");
  auto store = h.Store();
  CHECK(store.Metadata()->state == RunState::kAborted);
  CHECK(store.Metadata()->failure_reason == "aborted by the operator: block loose");
  CHECK(store.AttemptCount(aborted_index).value() == 0);  // not stored half-measured
  CHECK(h.Attempts().size() == 4);
  CHECK(!h.EventsWith("axes stopped").empty());
  CHECK(fs::exists(h.RunDir() / "report.yaml"));
}

TEST_CASE("the report command writes the report from the store mid-run and publishes its directory",
          "[runloop][control]") {
  Harness h;
  bool asked = false, checked = false;
  h.on_step = [&](RunStep step, int) {
    if (step != RunStep::kMove) return;
    const size_t n = h.Attempts().size();
    if (n == 10 && !asked) {
      asked = true;
      REQUIRE(h.commands.Push(Command(ControlCommandKind::kReport)));
    } else if (n == 11 && !checked) {
      checked = true;
      const YAML::Node report = h.Report();
      CHECK(report["metadata"]["state"].as<std::string>() == "running");
      // Asked during the 11th position: written between it and the 12th.
      CHECK(report["checks"]["positions_passed"].as<int>() == 11);
      CHECK(report["parameters"].size() == 0);
      CHECK(h.status.Get().last_report_dir == h.RunDir().string());
    }
  };
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(checked);
  CHECK(s.completed);
  CHECK(h.EventsWith("report written on request").size() == 1);
}

TEST_CASE("a signal stops the run safely and leaves it to be continued by the next start", "[runloop][control]") {
  Harness h;
  h.on_step = [&](RunStep step, int) {
    if (step == RunStep::kSettle && h.runs == 1 && h.Attempts().size() == 7) h.stop = true;
  };
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  CHECK(s.resumable);
  CHECK(Contains(s.message, "stopped by a signal"));
  CHECK(h.Store().Metadata()->state == RunState::kRunning);
  CHECK(h.Attempts().size() == 7);
  h.stop = false;
  const RunSummary again = h.Run();
  INFO(again.BriefReport());
  REQUIRE(again.completed);
  CHECK(again.positions_resumed == 7);
  CHECK(h.RunDirs() == 1);
  CHECK(h.EventsWith("resuming run").size() == 1);
}
