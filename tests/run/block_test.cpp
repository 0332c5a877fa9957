// The block's stream (docs/daemon.md §6.3) and the block settle (§6.2).
#include "runloop_util.hpp"

using namespace runloop;

namespace {
// The first stored attempt of the first planned position: the one the fault hit.
MeasuredPosition FirstAttempt(const Harness& h) {
  const auto attempts = h.Attempts();
  const int first = h.Store().Plan()->front().index;
  for (const auto& m : attempts)
    if (m.index == first && m.attempt == 1) return m;
  FAIL("no first attempt");
  return {};
}
std::string Failures(const MeasuredPosition& m) {
  std::string all;
  for (const auto& f : m.failures) all += f + "; ";
  return all;
}
}  // namespace

TEST_CASE("a counter gap in the dwell fails the attempt as frames lost, not as a host problem", "[runloop][block]") {
  for (int dropped : {55, 300}) {
    Harness h;
    Schedule(h.yaml, {{4.0, "drop_frames", dropped}});  // in the first dwell
    const RunSummary s = h.Run();
    INFO(dropped << " frames dropped; " << s.BriefReport());
    REQUIRE(s.completed);
    const MeasuredPosition m = FirstAttempt(h);
    INFO(Failures(m));
    CHECK_FALSE(m.passed);
    // A gap beyond checks.max_gap_samples shows as missing samples, counted
    // by the counter; 300 (3 s of the stream) already as the stream stopping
    // (no sample for 2 s). Either way the block's, not the host's.
    if (dropped < 100) {
      CHECK(Contains(Failures(m), "block stream: 55 of 400 samples missing in the dwell"));
      CHECK(Contains(Failures(m), "55 not received at all (counter gap"));
    } else {
      CHECK(Contains(Failures(m), "block stream: no sample for"));
    }
    CHECK_FALSE(Contains(Failures(m), "host fell behind"));
    CHECK(EstimatesInsideBounds(h.Report()) == 18);
  }
}

TEST_CASE("a block silent for 1 s fails the attempt as the block's, not as a host problem", "[runloop][block]") {
  Harness h;
  Schedule(h.yaml, {{4.0, "freeze_ms", 1000}});
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  const MeasuredPosition m = FirstAttempt(h);
  INFO(Failures(m));
  CHECK_FALSE(m.passed);
  // Its counter stood still: not a gap, a lasting lag behind the counter's time.
  CHECK(Contains(Failures(m), "block stream: the block stopped sending for about"));
  CHECK(Contains(Failures(m), "its counter stood still: no sample is missing"));
  CHECK_FALSE(Contains(Failures(m), "host fell behind"));
}

TEST_CASE("sporadic bad frames (a bit error rate on the line) fail no dwell, a burst of them fails one, named",
          "[runloop][block]") {
  {
    // 5e-6 per bit, 176 bits a frame: a frame in about 1,100 is hit, i.e. a
    // dwell of 400 samples loses one every third dwell or so.
    Harness h;
    h.yaml["hardware"]["simulator"]["faults"]["bit_error_ppb"] = 5000;
    const RunSummary s = h.Run();
    INFO(s.BriefReport());
    REQUIRE(s.completed);
    CHECK(s.remeasured == 0);
    CHECK(h.FailuresWith("block stream").empty());
    CHECK(h.status.Get().block.frames_bad_crc >= 5);  // about 18 expected in the 52 dwells read
    CHECK(EstimatesInsideBounds(h.Report()) == 18);
  }
  {
    Harness h;
    Schedule(h.yaml, {{4.0, "corrupt_frames", 12}});  // 12 in a row in the first dwell: 3 % of it
    const RunSummary s = h.Run();
    INFO(s.BriefReport());
    REQUIRE(s.completed);
    const MeasuredPosition m = FirstAttempt(h);
    INFO(Failures(m));
    CHECK_FALSE(m.passed);
    CHECK(Contains(Failures(m),
                   "block stream: 12 of 400 samples missing in the dwell (3 %, more than "
                   "checks.max_missing_fraction 1 %)"));
    CHECK(Contains(Failures(m), "12 in frames with a bad checksum (errors on the line)"));
  }
}

TEST_CASE("a short counter gap passes the dwell (the mean of the rest is used), a frozen converter still fails",
          "[runloop][block]") {
  {
    Harness h;
    Schedule(h.yaml, {{4.0, "drop_frames", 3}});
    const RunSummary s = h.Run();
    INFO(s.BriefReport());
    REQUIRE(s.completed);
    const MeasuredPosition m = FirstAttempt(h);
    INFO(Failures(m));
    CHECK(m.passed);
    CHECK(h.status.Get().block.samples_missing == 3);
    CHECK(h.status.Get().block.counter_gaps == 1);
    CHECK(EstimatesInsideBounds(h.Report()) == 18);
  }
  {
    // The converter holds its counts through the first position (frames and
    // counter go on), and 3 frames are lost there too: still a frozen
    // converter, not a stream fault that the tolerance would let through.
    Harness h;
    h.yaml["hardware"]["simulator"]["faults"]["adc_hold_next_position_ms"] = 6000;
    Schedule(h.yaml, {{4.0, "drop_frames", 3}});
    const RunSummary s = h.Run();
    INFO(s.BriefReport());
    REQUIRE(s.completed);
    const MeasuredPosition m = FirstAttempt(h);
    INFO(Failures(m));
    CHECK_FALSE(m.passed);
    CHECK(Contains(Failures(m), "a frozen converter"));
    CHECK_FALSE(Contains(Failures(m), "block stream"));
  }
}

TEST_CASE("a block streaming 5 times faster than block.sample_rate_hz is named for its rate", "[runloop][block]") {
  Harness h;
  h.yaml["hardware"]["simulator"]["block"]["sample_rate_hz"] = 500;
  h.yaml["run"]["max_consecutive_failed"] = 1;
  h.edit = [](DaemonConfig& c) { c.block.sample_rate_hz = 100; };  // what the configuration says
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  CHECK(s.state == RunState::kFailed);
  const MeasuredPosition m = FirstAttempt(h);
  INFO(Failures(m));
  CHECK(Contains(Failures(m), "block stream: the samples arrived at about 5"));  // ~500 Hz
  CHECK(Contains(Failures(m), "faster than block.sample_rate_hz = 100 Hz"));
  CHECK_FALSE(Contains(Failures(m), "host fell behind"));
}

TEST_CASE("garbage on the block's line is parsed around and the run completes", "[runloop][block]") {
  Harness h;
  Schedule(h.yaml, {{80, "garbage_bytes_s", 3000}, {120, "garbage_bytes_s", 0}});
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  CHECK(h.status.Get().block.garbage_bytes > 50000);
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}

TEST_CASE("the block's port gone for 1.5 s is reopened and the dwell restarted", "[runloop][block]") {
  Harness h;
  Schedule(h.yaml, {{200, "block_port_gone_ms", 1500}});
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  CHECK(h.EventsWith("block stream error").size() == 1);
  CHECK(h.EventsWith("block reopened after").size() == 1);
  CHECK(h.status.Get().block.reconnects == 1);
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}

TEST_CASE("the block's port gone longer than run.io_recovery_s stops the run to be continued", "[runloop][block]") {
  Harness h;
  h.yaml["run"]["io_recovery_s"] = 5;
  Schedule(h.yaml, {{200, "block_port_gone_ms", 30000}});
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  CHECK(s.resumable);
  CHECK(Contains(s.message, "reopening for 5 s (run.io_recovery_s) failed"));
  CHECK(h.Store().Metadata()->state == RunState::kRunning);
  h.yaml["hardware"]["simulator"]["faults"]["schedule"] = YAML::Node(YAML::NodeType::Sequence);
  const RunSummary again = h.Run();
  INFO(again.BriefReport());
  CHECK(again.completed);
  CHECK(again.positions_resumed > 20);
  CHECK(h.RunDirs() == 1);
}

namespace {
// Finding 11: a warm-up of 20 mm/s² re-triggered by every move, and the block
// settle of the fault campaign (docs/reliability.md).
void WarmupAfterEveryMove(YAML::Node& y, double tau_s) {
  auto w = y["hardware"]["simulator"]["block"]["warmup"];
  w["amplitude"] = 0.03;
  w["after_move"] = 0.02;
  w["tau_s"] = tau_s;
  BlockSettleForWarmup(y);
}
}  // namespace

TEST_CASE("a warm-up re-triggered by every move is waited out by the block settle", "[runloop][block]") {
  Harness h;
  WarmupAfterEveryMove(h.yaml, 6.0);
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}

TEST_CASE("without the block settle the same warm-up leaves estimates outside their bounds or fails the run",
          "[runloop][block]") {
  Harness h;
  WarmupAfterEveryMove(h.yaml, 6.0);
  h.yaml["run"]["block_settle_min_s"] = 0.0;
  h.yaml["run"]["block_settle_window_s"] = 0.0;
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  // The test above is not vacuous: this run must not complete with all 18 inside.
  int inside = 0;
  if (s.completed)
    for (const auto& p : h.Report()["parameters"])
      inside += std::abs(p["estimate"].as<double>() - p["truth"].as<double>()) <= p["guaranteed_error"].as<double>();
  CHECK((!s.completed || inside < 18));
}

TEST_CASE("a warm-up that never settles stops the run safely after a few positions", "[runloop][block]") {
  Harness h;
  WarmupAfterEveryMove(h.yaml, 60.0);
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  CHECK(s.state == RunState::kFailed);
  CHECK(Contains(s.message, "in a row failed"));
  CHECK(Contains(s.message, "the block did not settle within run.block_settle_timeout_s"));
  CHECK(!h.EventsWith("axes stopped").empty());
}
