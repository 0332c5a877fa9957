// The stream and coverage checks of one dwell (dwell_checks.hpp): each fault
// named for its side, the block's or the host's.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "standcal/checks/dwell_checks.hpp"

using namespace standcal::settings;
using namespace standcal::checks;
namespace drivers = standcal::drivers;
using Catch::Contains;

namespace {
// n samples at `rate` Hz from counter c0, arriving `latency` s after their time,
// read by a host with the given allowance (stand seconds).
DwellTiming Stream(size_t n, double rate = 100, double arrival_rate = 100, double allowance = 0.05) {
  DwellTiming t;
  t.sample_rate_hz = rate;
  t.host_allowance_s = allowance;
  for (size_t k = 0; k < n; ++k) {
    t.counters.push_back(uint32_t(1000 + k));
    t.arrival_s.push_back(0.003 + double(k) / arrival_rate);
  }
  t.longest_silence_s = 1 / arrival_rate;
  return t;
}
}  // namespace

TEST_CASE("StreamProblem: consecutive samples at the configured rate pass", "[daemon][dwell]") {
  CHECK(StreamProblem(Stream(400)) == "");
  // Jitter of the host within its allowance is not the block's fault.
  DwellTiming t = Stream(400);
  for (size_t k = 0; k < t.arrival_s.size(); k += 7) t.arrival_s[k] += 0.04;
  CHECK(StreamProblem(t) == "");
}

namespace {
// Removes the samples at `ks` (sorted) from t, as lost: the sample after each
// gap carries `why`.
void Lose(DwellTiming& t, std::vector<size_t> ks, drivers::LossesBefore why) {
  if (t.losses.size() != t.counters.size()) t.losses.assign(t.counters.size(), {});
  for (size_t i = ks.size(); i-- > 0;) {
    const size_t k = ks[i];
    t.losses[k + 1].Add(t.losses[k]);
    t.losses[k + 1].Add(why);
    t.counters.erase(t.counters.begin() + long(k));
    t.arrival_s.erase(t.arrival_s.begin() + long(k));
    t.losses.erase(t.losses.begin() + long(k));
  }
}
drivers::LossesBefore BadFrame() {
  drivers::LossesBefore l;
  l.bad_frames = 1;
  return l;
}
}  // namespace

TEST_CASE("StreamProblem: a counter gap longer than checks.max_gap_samples fails, with the count and cause",
          "[daemon][dwell]") {
  DwellTiming t = Stream(400);
  for (size_t k = 200; k < t.counters.size(); ++k) {
    t.counters[k] += 55;
    t.arrival_s[k] += 0.55;  // the time the lost samples took
  }
  const std::string p = StreamProblem(t);
  CHECK_THAT(p, Contains("block stream: 55 of 455 samples missing in the dwell (12.1 %, more than "
                         "checks.max_missing_fraction 1 %) in 1 gap, the longest 55 after counter 1199"));
  CHECK_THAT(p, Contains("55 not received at all (counter gap: the block did not send them"));
  CheckOptions lax;
  lax.max_missing_fraction = 0.5;
  CHECK_THAT(StreamProblem(t, lax), Contains("a gap of 55 samples after counter 1199 (more than "
                                             "checks.max_gap_samples 10): 55 not received at all (counter gap"));
  lax.max_gap_samples = 55;
  CHECK(StreamProblem(t, lax) == "");
  t.counters[300] = 5;  // a counter that went back
  CHECK_THAT(StreamProblem(t), Contains("went back"));
}

TEST_CASE("StreamProblem: sporadic bad frames within the limits pass, too many fail, named bad checksums",
          "[daemon][dwell]") {
  // 1 kHz, 10 s: at a bit error rate of 1e-6 a 40-byte frame fails every 2-3 s.
  DwellTiming t = Stream(10000, 1000, 1000);
  Lose(t, {2100, 4700, 7300, 9900}, BadFrame());
  CHECK(t.counters.size() == 9996);
  CHECK(StreamProblem(t) == "");
  // Over the fraction: 1.2 % of the dwell, each gap one frame.
  DwellTiming many = Stream(10000, 1000, 1000);
  std::vector<size_t> ks;
  for (size_t k = 50; k < 9950; k += 83) ks.push_back(k);
  Lose(many, ks, BadFrame());
  const std::string p = StreamProblem(many);
  CHECK_THAT(p, Contains("block stream: 120 of 10000 samples missing in the dwell (1.2 %, more than "
                         "checks.max_missing_fraction 1 %) in 120 gaps, the longest 1 after counter"));
  CHECK_THAT(p, Contains(": 120 in frames with a bad checksum (errors on the line)"));
  CheckOptions lax;
  lax.max_missing_fraction = 0.02;
  CHECK(StreamProblem(many, lax) == "");
}

TEST_CASE("StreamProblem: each cause named — host buffer overflow, invalid samples, frames hit in their sync",
          "[daemon][dwell]") {
  drivers::LossesBefore overflow;
  overflow.overflowed = 1;
  DwellTiming t = Stream(4000, 1000, 1000);
  std::vector<size_t> burst;
  for (size_t k = 1000; k < 1030; ++k) burst.push_back(k);
  Lose(t, burst, overflow);
  CHECK_THAT(StreamProblem(t), Contains("a gap of 30 samples after counter 1999 (more than checks.max_gap_samples "
                                        "10): 30 dropped by the host's buffer (host buffer overflow"));
  // Invalid samples are never tolerated: their loss depends on the signal.
  drivers::LossesBefore invalid;
  invalid.invalid = 1;
  DwellTiming flagged = Stream(4000, 1000, 1000);
  Lose(flagged, {500}, invalid);
  CHECK_THAT(StreamProblem(flagged), Contains("1 sample of the dwell flagged invalid by the block's status bits"));
  // A frame whose sync word was hit is not even found: a counter gap with garbage.
  drivers::LossesBefore garbage;
  garbage.garbage_bytes = 40;
  DwellTiming sync = Stream(4000, 1000, 1000);
  std::vector<size_t> frames;
  for (size_t k = 100; k < 3900; k += 70) frames.push_back(k);
  Lose(sync, frames, garbage);
  CHECK_THAT(StreamProblem(sync), Contains("55 lost on the line (counter gap, with 2200 bytes of garbage in their "
                                           "place: frames damaged or cut short"));
  // Slots lost at the dwell's end count too.
  DwellTiming tail = Stream(4000, 1000, 1000);
  tail.slots = 4050;
  tail.trailing_losses.overflowed = 50;
  CHECK_THAT(StreamProblem(tail), Contains("the longest 50 after counter 4999: 50 dropped by the host's buffer"));
}

TEST_CASE("StreamProblem: with a counter gaps are counted, not timed — a host pause passes, a block pause fails",
          "[daemon][dwell]") {
  // A loaded host: its reader paused 54 ms, then caught up (the samples of
  // the pause arrived together). The counter has no gap: nothing is wrong.
  DwellTiming t = Stream(4000, 1000, 1000);
  for (size_t k = 2000; k < 2054; ++k) t.arrival_s[k] = t.arrival_s[2054];
  t.longest_silence_s = 0.054;
  CHECK(StreamProblem(t) == "");
  // The same timing without a counter (the host's count): a silence.
  t.has_counter = false;
  t.longest_silence_s = 0.2;
  CHECK_THAT(StreamProblem(t), Contains("no sample for 0.2 s while the host was reading (allowed 0.05 s)"));
  // The block itself stood still for 1 s (its counter with it): every sample
  // after arrives 1 s later than its counter time says.
  DwellTiming paused = Stream(4000, 1000, 1000);
  for (size_t k = 2500; k < 4000; ++k) paused.arrival_s[k] += 1.0;
  CHECK_THAT(StreamProblem(paused), Contains("the block stopped sending for about 1 s after counter 3499 (its "
                                             "counter stood still: no sample is missing"));
  // At a high time scale the host's allowance is larger: 1 s is within it.
  paused.host_allowance_s = 10;
  CHECK(StreamProblem(paused) == "");
}

TEST_CASE("StreamProblem: samples arriving 5x faster (or slower) than configured are named with the rate",
          "[daemon][dwell]") {
  const std::string fast = StreamProblem(Stream(400, 100, 500));
  CHECK_THAT(fast, Contains("about 5") && Contains("Hz, faster than block.sample_rate_hz = 100 Hz"));
  const std::string slow = StreamProblem(Stream(400, 100, 50));
  CHECK_THAT(slow, Contains("slower than block.sample_rate_hz = 100 Hz"));
  // 2 % off over a 4 s dwell is within the tolerance (host allowance, 2 periods).
  CHECK(StreamProblem(Stream(400, 100, 102)) == "");
}

TEST_CASE("CheckDwell: encoder readings that do not cover the samples fail the position, naming the cause",
          "[daemon][dwell]") {
  PositionSeries s;
  DwellTiming t = Stream(400);
  for (size_t k = 0; k < 400; ++k) {
    s.accel_t_s.push_back(k / 100.0);
    for (int a = 0; a < 3; ++a) s.accel[a].push_back(9.81 * (a == 2) + 1e-4 * std::sin(double(k) * 1.7 + a));
  }
  // Readings only in the first second of the 4 s dwell.
  for (int i = 0; i < 5; ++i) {
    s.angle_t_s.push_back(0.2 * i);
    s.alpha_deg.push_back(10);
    s.beta_deg.push_back(20);
  }
  CheckOptions o;
  o.min_samples = 100;
  o.accel_spread_max = 1;
  auto r = CheckDwell(s, t, o, 0.2, 4.0);
  REQUIRE(r.ok());
  CHECK_FALSE(r->passed);
  REQUIRE(!r->failures.empty());
  CHECK_THAT(r->failures.back(), Contains("encoders:") && Contains("were late"));
  t.longest_host_stall_s = 2.0;
  CHECK_THAT(CheckDwell(s, t, o, 0.2, 4.0)->failures.back(),
             Contains("the host fell behind the block stream (its reading paused for 2 s)"));
  t.longest_encoder_read_s = 1.0;
  CHECK_THAT(CheckDwell(s, t, o, 0.2, 4.0)->failures.back(),
             Contains("the turntable answered slowly (an encoder read took 1 s)"));
  t.encoder_error = "exception reply";
  CHECK_THAT(CheckDwell(s, t, o, 0.2, 4.0)->failures.back(), Contains("encoder reads failed (last: exception reply)"));
  // A stream problem comes first and alone: the coverage would only repeat it.
  for (size_t k = 100; k < t.counters.size(); ++k) {
    t.counters[k] += 30;
    t.arrival_s[k] += 0.3;
  }
  const auto with_gap = CheckDwell(s, t, o, 0.2, 4.0);
  CHECK_THAT(with_gap->failures.front(), Contains("30 of 430 samples missing"));
  for (const auto& f : with_gap->failures) CHECK_THAT(f, !Contains("encoders:"));
}
