// Attempts, re-measures and the consecutive-failure stop (docs/daemon.md §6.4).
#include <set>

#include "runloop_util.hpp"

using namespace runloop;

TEST_CASE("an unstable position is detected, re-measured and reported", "[runloop][attempts]") {
  Harness h;
  // 5 mg of vibration during the first 12 s: the first dwell sees it, a later attempt does not.
  h.yaml["hardware"]["simulator"]["faults"]["vibration_ug"] = 5000;
  h.yaml["hardware"]["simulator"]["faults"]["vibration_until_s"] = 12.0;
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  std::set<int> failed;
  for (const auto& m : h.Attempts())
    if (!m.passed) {
      failed.insert(m.index);
      bool spread = false;
      for (const auto& f : m.failures) spread |= Contains(f, "spread");
      CHECK(spread);  // the vibration, nothing else
    }
  REQUIRE(!failed.empty());
  CHECK(s.remeasured == int(failed.size()));
  const auto completed = h.Store().CompletedPositions().value();
  for (int index : failed)
    CHECK(std::any_of(completed.begin(), completed.end(), [&](const auto& m) { return m.index == index; }));
  // positions.csv marks them re-measured (attempts > 1).
  CHECK(h.Report()["checks"]["positions_remeasured"].as<int>() == int(failed.size()));
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}

TEST_CASE("a position that stays unstable is reported failed, never silently used", "[runloop][attempts]") {
  Harness h;
  h.yaml["run"]["max_attempts"] = 2;
  h.yaml["hardware"]["simulator"]["faults"]["vibration_ug"] = 5000;
  h.yaml["hardware"]["simulator"]["faults"]["vibration_until_s"] = 40.0;
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  CHECK_FALSE(s.completed);
  CHECK(s.state == RunState::kFailed);
  CHECK(s.failed_positions >= 1);
  CHECK(Contains(s.message, "failed their checks"));
  CHECK(h.Store().Metadata()->state == RunState::kFailed);
  const YAML::Node report = h.Report();
  CHECK(report["parameters"].size() == 0);  // no estimate from incomplete data
  CHECK(report["checks"]["positions_failed"].as<int>() == s.failed_positions);
}

TEST_CASE("remeasure_failed_at_end: positions that failed max_attempts times get a second round",
          "[runloop][attempts]") {
  Harness h;
  h.yaml["run"]["max_attempts"] = 2;
  h.yaml["run"]["remeasure_failed_at_end"] = true;
  h.yaml["hardware"]["simulator"]["faults"]["vibration_ug"] = 5000;
  h.yaml["hardware"]["simulator"]["faults"]["vibration_until_s"] = 40.0;
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  const auto again = h.EventsWith("measured again at the end of the run");
  REQUIRE(!again.empty());
  int third_attempts = 0;
  for (const auto& m : h.Attempts()) third_attempts += m.attempt == 3 && m.passed;
  CHECK(third_attempts == int(again.size()));
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}

TEST_CASE("run.max_consecutive_failed positions failing in a row stop the run safely", "[runloop][attempts]") {
  Harness h;
  h.yaml["run"]["max_consecutive_failed"] = 3;
  h.yaml["hardware"]["simulator"]["faults"]["vibration_ug"] = 5000;  // for ever
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  CHECK(s.state == RunState::kFailed);
  CHECK(Contains(s.message, "3 positions in a row failed their checks 3 times each"));
  CHECK(h.Attempts().size() == 9);  // not one attempt more
  CHECK(!h.EventsWith("axes stopped").empty());
  CHECK(fs::exists(h.RunDir() / "report.yaml"));  // the report shows what was measured
}

TEST_CASE("creep after settling and extra drift fail their attempts, which are measured again", "[runloop][attempts]") {
  Harness h;
  h.yaml["run"]["remeasure_failed_at_end"] = true;  // the drift outlasts three attempts
  Schedule(h.yaml, {{100, "creep_mdeg_s", 1},
                    {130, "creep_mdeg_s", 0},
                    {250, "extra_drift_ug_s", 100},
                    {270, "extra_drift_ug_s", 0}});
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  CHECK(!h.FailuresWith("alpha").empty());          // the creep: the angle checks
  CHECK(!h.FailuresWith("accelerometer").empty());  // the drift: a trend
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}

TEST_CASE("an axis stalling short of its targets fails the attempts (missed target) and stops the run safely",
          "[runloop][attempts]") {
  Harness h;
  Schedule(h.yaml, {{0, "stall_axis", 1}, {100, "stall_mdeg", 100}});
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  CHECK(s.state == RunState::kFailed);
  CHECK(Contains(s.message, "in a row failed"));
  CHECK(Contains(s.message, "missed target"));
  const auto missed = h.FailuresWith("missed target after 3 attempts");
  CHECK(missed.size() == 15);  // 5 positions × 3 attempts, each stored with the numbers
  CHECK(Contains(missed.front(), "deadband"));
  CHECK(!h.EventsWith("axes stopped").empty());
}

TEST_CASE("a stall that passes: the missed positions are measured again and the run completes", "[runloop][attempts]") {
  Harness h;
  h.yaml["run"]["remeasure_failed_at_end"] = true;
  Schedule(h.yaml, {{0, "stall_axis", 0}, {100, "stall_mdeg", 50}, {120, "stall_mdeg", 0}});
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  CHECK(!h.FailuresWith("missed target").empty());
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}
