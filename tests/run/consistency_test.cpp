// The consistency check after estimation and its re-measure (docs/daemon.md §6.5).
#include "runloop_util.hpp"

using namespace runloop;

// 500 µg (25 σ) on the block for exactly one position (knob 116: from the end
// of one move to the end of the next): constant over the dwell, so every
// per-position check passes; only the consistency check can see it.
TEST_CASE("an offset step no position check can see is found by the consistency check and re-measured",
          "[runloop][consistency]") {
  Harness h;
  Schedule(h.yaml, {{200, "offset_next_position_ug", 500}});
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  const auto found = h.EventsWith("the measurements are inconsistent with sigma");
  REQUIRE(found.size() == 1);  // one biased position: the first one measured again is the right one
  CHECK(Contains(found.front(), "again; the other positions predict it worst"));
  CHECK(Contains(found.front(), ": measuring position "));
  CHECK(h.EventsWith("(2 of run.consistency_remeasure").empty());
  CHECK(h.EventsWith("consistency with sigma").size() == 2);  // before and after the re-measure
  CHECK(s.remeasured == 1);
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}

TEST_CASE("with consistency_remeasure 0 the same offset step stops the run safely as inconsistent",
          "[runloop][consistency]") {
  Harness h;
  h.yaml["run"]["consistency_remeasure"] = 0;
  Schedule(h.yaml, {{200, "offset_next_position_ug", 500}});
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  CHECK(s.state == RunState::kFailed);
  CHECK(Contains(s.message, "the measurements are inconsistent with sigma"));
  CHECK(!h.EventsWith("axes stopped").empty());
  const YAML::Node report = h.Report();
  CHECK(report["metadata"]["state"].as<std::string>() == "failed");  // never reported as a success
  CHECK(Contains(report["metadata"]["failure_reason"].as<std::string>(), "inconsistent with sigma"));
}
