// The turntable's faults and link problems (docs/daemon.md §6.1).
#include "runloop_util.hpp"
#include "standcal/sim/stand.hpp"

using namespace runloop;

TEST_CASE("a drive fault during the run is reset and the move re-commanded", "[runloop][stand]") {
  Harness h;
  Schedule(h.yaml, {{90, "drive_fault", 1}});
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  CHECK(h.EventsWith("resetting the fault").size() == 1);
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}

TEST_CASE("an e-stop stops the run safely and is never released by software", "[runloop][stand]") {
  Harness h;
  Schedule(h.yaml, {{100, "estop", 1}});
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  CHECK(s.state == RunState::kFailed);
  CHECK_FALSE(s.resumable);
  CHECK(Contains(s.message, "emergency stop is active"));
  CHECK(Contains(h.Store().Metadata()->failure_reason, "Release the e-stop"));
  CHECK(!h.EventsWith("axes stopped").empty());
  CHECK(h.EventsWith("resetting the fault").empty());
  // Still pressed: nothing sent the e-stop reset.
  CHECK((h.parts.rig->rig().stand().StatusWord() & sim::status_bits::kEstop) != 0);
}

TEST_CASE("after a controller restart the axes are enabled again, no fault is reset", "[runloop][stand]") {
  Harness h;
  Schedule(h.yaml, {{100, "controller_restart_ms", 2000}});
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  CHECK(h.EventsWith("the axes are not enabled (the controller restarted?); enabling them").size() == 1);
  CHECK(h.EventsWith("resetting the fault").empty());
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}

TEST_CASE("Modbus timeouts, exception replies, slow replies and refused connections are retried and survived",
          "[runloop][stand]") {
  Harness h;
  Schedule(h.yaml, {{60, "drop_requests", 2},
                    {150, "exception_replies", 3},
                    {250, "disconnect_ms", 300},
                    {320, "disconnect_ms", 2500},
                    {380, "response_delay_ms", 800},
                    {385, "response_delay_ms", 0}});
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  CHECK(h.EventsWith("retrying").size() >= 3);  // in a move, while settling, during a dwell
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}

TEST_CASE("every turntable reply 1 s late: the dwells take their stand time and none fails (8 s dwells)",
          "[runloop][stand]") {
  Harness h;
  h.yaml["run"]["dwell_s"] = 8.0;  // readings 1 s apart cover it (at most dwell / 4 between two)
  h.yaml["turntable"]["response_timeout_s"] = 2.0;
  h.yaml["hardware"]["simulator"]["faults"]["response_delay_ms"] = 1000;
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  CHECK(s.remeasured == 0);
  CHECK(h.FailuresWith("encoders").empty());
  // A late read is not made up for: about one read per reply time, not one
  // per run.angle_read_interval_s (0.2 s: 40 of them, 40 s a dwell).
  const auto attempts = h.Attempts();
  REQUIRE_FALSE(attempts.empty());
  CHECK(attempts.front().alpha.samples >= 5);
  CHECK(attempts.front().alpha.samples <= 12);
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}

TEST_CASE(
    "encoder reads that fail during a dwell are retried with back-off, six exception replies do not fail the attempt",
    "[runloop][stand]") {
  Harness h;
  Schedule(h.yaml, {{4.0, "exception_replies", 6}});  // in the first dwell (3.3 s – 7.3 s of virtual time)
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  CHECK(h.EventsWith("encoder read failed during the dwell").size() == 1);
  CHECK(h.EventsWith("encoders readable again").size() == 1);
  const auto attempts = h.Attempts();
  CHECK(attempts.front().index == h.Store().Plan()->front().index);
  CHECK(attempts.front().passed);  // the first position's first attempt
  CHECK(h.FailuresWith("encoders").empty());
}

TEST_CASE(
    "a link lost longer than run.io_recovery_s stops the run to be continued, the next start reuses the positions",
    "[runloop][stand]") {
  Harness h;
  h.yaml["run"]["io_recovery_s"] = 5;
  Schedule(h.yaml, {{100, "disconnect_ms", 20000}});
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  CHECK_FALSE(s.completed);
  CHECK(s.resumable);
  CHECK(Contains(s.message, "run.io_recovery_s"));
  CHECK(Contains(s.message, "start again with the same data directory to continue it"));
  CHECK(Contains(s.message, "positions measured are reused"));
  {
    auto store = h.Store();
    CHECK(store.Metadata()->state == RunState::kRunning);  // unfinished: resumed by the next start
    CHECK(Contains(store.Metadata()->failure_reason, "run.io_recovery_s"));
    // The axes could not be stopped over a dead link: an error, not an info line.
    bool stop_error = false;
    for (const auto& e : store.Events().value())
      if (Contains(e.text, "could not command the axes to stop")) stop_error = e.level == EventLevel::kError;
    CHECK(stop_error);
  }
  // The report shows what was measured so far.
  REQUIRE(fs::exists(h.RunDir() / "report.yaml"));
  CHECK(h.Report()["checks"]["positions_passed"].as<int>() > 5);
  const size_t stored = h.Store().CompletedPositions()->size();

  h.yaml["hardware"]["simulator"]["faults"]["schedule"] = YAML::Node(YAML::NodeType::Sequence);  // the link is back
  const RunSummary again = h.Run();
  INFO(again.BriefReport());
  REQUIRE(again.completed);
  CHECK(h.RunDirs() == 1);
  CHECK(again.positions_resumed == int(stored));
  CHECK(again.positions_measured_now == 52 - int(stored));
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}

TEST_CASE("status during a link outage: updated, the errors counted, last_error says it is retrying",
          "[runloop][stand]") {
  Harness h;
  Schedule(h.yaml, {{100, "disconnect_ms", 7000}});
  bool marked = false, checked = false;
  StatusSnapshot seen;
  h.on_hardware = [&](FakeHardware& parts) {
    parts.clock->OnAdvance([&, clock = parts.clock.get()](WallTime) {
      const double t = clock->Elapsed().count();
      if (!marked && t > 101) {
        h.status.Update([](StatusSnapshot& s) { s.updated_utc = "stale"; });
        marked = true;
      }
      if (marked && !checked && t > 105) {
        seen = h.status.Get();
        checked = true;
      }
    });
  };
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  REQUIRE(checked);
  CHECK(seen.updated_utc != "stale");
  CHECK(seen.turntable.errors > 0);
  CHECK(Contains(seen.turntable.last_error, "Connection refused"));
  CHECK(Contains(seen.last_error, "retrying in"));
}
