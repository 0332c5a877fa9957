// Whole calibrations on the fake backend: what a run produces.
#include "runloop_util.hpp"

using namespace runloop;

TEST_CASE("fake backend: a full calibration in-process, every estimate within its guaranteed bound", "[runloop]") {
  Harness h;
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  CHECK(s.state == RunState::kCompleted);
  CHECK(s.positions_total == 52);
  CHECK(s.positions_measured_now == 52);
  const YAML::Node report = h.Report();
  CHECK(report["metadata"]["state"].as<std::string>() == "completed");
  CHECK(report["metadata"]["stand"].as<std::string>() == "in-process fake stand (simulated)");
  CHECK(report["parameters"].size() == 18);
  CHECK(EstimatesInsideBounds(report) == 18);
  for (const char* f : {"report.html", "report.svg", "positions.csv", "plan.yaml", "truth.yaml", "simulator.yaml"})
    CHECK(fs::exists(h.RunDir() / f));
  auto store = h.Store();
  CHECK(store.IntegrityCheck().ok());
  CHECK(store.Metadata()->state == RunState::kCompleted);
  // The consistency check ran and found the data consistent.
  const auto consistency = h.EventsWith("consistency with sigma: sigma_min / sigma = ");
  REQUIRE(consistency.size() == 1);
  // Virtual time: the run took the stand minutes it would on a bench (moves,
  // 1 s settles, 4 s dwells), computed in a fraction of that.
  CHECK(h.parts.clock->Elapsed().count() > 52 * 5.0);
  CHECK(s.wall_seconds < h.parts.clock->Elapsed().count() / 10);
}

TEST_CASE("fake backend: the same configuration gives the same measurements (deterministic)", "[runloop]") {
  Harness a, b;
  REQUIRE(a.Run().completed);
  REQUIRE(b.Run().completed);
  const auto ma = a.Attempts(), mb = b.Attempts();
  REQUIRE(ma.size() == mb.size());
  for (size_t i = 0; i < ma.size(); ++i) {
    CHECK(ma[i].index == mb[i].index);
    for (int k = 0; k < 3; ++k) CHECK(ma[i].accel[k].kept.mean == mb[i].accel[k].kept.mean);
  }
}

TEST_CASE("the final summary line is never cut, also with a long reason in UTF-8", "[runloop]") {
  RunSummary s;
  s.state = RunState::kFailed;
  s.run_id = "20261216T000000Z-abcd";
  std::string reason;
  for (int i = 0; i < 80; ++i) reason += "α≠β ";  // multi-byte characters, ~560 bytes
  s.message = reason + "END";
  const std::string line = s.BriefReport();
  CHECK(line.size() > 600);
  CHECK(line.rfind("END") == line.size() - 3);
  CHECK(line.find(reason) != std::string::npos);
}
