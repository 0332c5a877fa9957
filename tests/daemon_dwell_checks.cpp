// The stream and coverage checks of one dwell (dwell_checks.hpp): each fault
// named for its side, the block's or the host's.
#include <catch2/catch.hpp>

#include <cmath>

#include "standcal/checks/dwell_checks.hpp"

using namespace standcal::settings;
using namespace standcal::checks;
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

TEST_CASE("StreamProblem: a counter gap is frames lost, with the count", "[daemon][dwell]") {
  DwellTiming t = Stream(400);
  for (size_t k = 200; k < t.counters.size(); ++k) t.counters[k] += 55;
  const std::string p = StreamProblem(t);
  CHECK_THAT(p, Contains("55 samples missing in the dwell (1 gap, the first after counter 1199)"));
  CHECK_THAT(p, Contains("must be consecutive"));
  t.counters[300] = 5;  // a counter that went back
  CHECK_THAT(StreamProblem(t), Contains("went back"));
}

TEST_CASE("StreamProblem: a silence longer than 10 sample periods is the block stopping", "[daemon][dwell]") {
  DwellTiming t = Stream(400);
  t.longest_silence_s = 1.0;
  CHECK_THAT(StreamProblem(t), Contains("no sample for 1 s while the host was reading (allowed 0.1 s)"));
  // At a high time scale the host's allowance is larger: 1 s is within it.
  t.host_allowance_s = 10;
  CHECK(StreamProblem(t) == "");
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
  t.encoder_error = "exception reply";
  CHECK_THAT(CheckDwell(s, t, o, 0.2, 4.0)->failures.back(), Contains("encoder reads failed (last: exception reply)"));
  // A stream problem comes first and alone: the coverage would only repeat it.
  t.counters[100] += 3;
  for (size_t k = 101; k < t.counters.size(); ++k) t.counters[k] += 3;
  const auto with_gap = CheckDwell(s, t, o, 0.2, 4.0);
  CHECK_THAT(with_gap->failures.front(), Contains("3 samples missing"));
  for (const auto& f : with_gap->failures) CHECK_THAT(f, !Contains("encoders:"));
}
