#include "standcal/checks/dwell_checks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace standcal::checks {

namespace {
std::string Num(double v, const char* format = "%.3g") {
  char b[64];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

// The smallest (arrival − counter time) over samples [from, to): the host
// can only add latency, so this lower envelope follows the block's own clock.
double MinLatency(const DwellTiming& t, size_t from, size_t to) {
  double m = INFINITY;
  for (size_t k = from; k < to; ++k)
    m = std::min(m, t.arrival_s[k] - double(uint32_t(t.counters[k] - t.counters[0])) / t.sample_rate_hz);
  return m;
}
}  // namespace

std::string StreamProblem(const DwellTiming& t) {
  const size_t n = t.counters.size();
  if (n < 2 || !(t.sample_rate_hz > 0) || t.arrival_s.size() != n) return "";
  // Consecutive samples (docs/protocols.md §2: the counter counts every sample).
  uint64_t missing = 0;
  size_t gaps = 0, first_gap = 0;
  for (size_t k = 1; k < n; ++k) {
    const uint32_t step = t.counters[k] - t.counters[k - 1];
    if (step == 1) continue;
    if (step == 0 || step > 0x80000000u)
      return "block stream: the sample counter went back from " + std::to_string(t.counters[k - 1]) + " to " +
             std::to_string(t.counters[k]) + " during the dwell (the block restarted?)";
    if (gaps++ == 0) first_gap = k;
    missing += step - 1;
  }
  if (missing > 0)
    return "block stream: " + std::to_string(missing) + " samples missing in the dwell (" + std::to_string(gaps) +
           " gap" + (gaps == 1 ? "" : "s") + ", the first after counter " + std::to_string(t.counters[first_gap - 1]) +
           "): frames lost on the line or by the block — a dwell's samples must be consecutive";
  const double period = 1.0 / t.sample_rate_hz;
  const double max_silence = std::max(10 * period, t.host_allowance_s);
  if (t.longest_silence_s > max_silence)
    return "block stream: no sample for " + Num(t.longest_silence_s) + " s while the host was reading (allowed " +
           Num(max_silence) + " s): the block stopped sending";
  // Rate: the lower envelope of the latency drifts by (nominal/actual − 1)
  // per second of counter time when the block runs at another rate.
  if (n >= 6) {
    const size_t third = n / 3;
    const double early = MinLatency(t, 0, third), late = MinLatency(t, n - third, n);
    const double span = double(uint32_t(t.counters[n - 1] - t.counters[0])) * period;
    const double drift = late - early;
    const double tolerance = 2 * t.host_allowance_s + 2 * period;
    if (span > 0 && std::abs(drift) > tolerance) {
      const double actual = t.sample_rate_hz / std::max(1e-9, 1 + drift / (span * 2.0 / 3.0));
      if (drift < 0)
        return "block stream: the samples arrived at about " + Num(actual) +
               " Hz, faster than block.sample_rate_hz = " + Num(t.sample_rate_hz) +
               " Hz: the block is configured for another rate (the counter times would be wrong)";
      return "block stream: the samples arrived at about " + Num(actual) +
             " Hz, slower than block.sample_rate_hz = " + Num(t.sample_rate_hz) +
             " Hz (a slower block, or a host that cannot keep up with the stream)";
    }
  }
  return "";
}

Result<PositionCheckResult> CheckDwell(const PositionSeries& series, const DwellTiming& timing,
                                       const settings::CheckOptions& checks, double angle_read_interval_s,
                                       double dwell_s) {
  auto checked = CheckPosition(series, checks);
  if (!checked.ok()) return checked;
  PositionCheckResult& check = checked.value();
  if (const std::string stream = StreamProblem(timing); !stream.empty()) {
    check.passed = false;
    check.failures.insert(check.failures.begin(), stream);
    return checked;  // the encoder coverage would only repeat it
  }
  if (series.accel_t_s.empty()) return checked;
  // The samples the calibration uses: from the earliest any accelerometer
  // keeps after its transient cut, to the last one.
  double start = series.accel_t_s.back();
  for (const auto& a : check.accel)
    if (a.cut.first_kept < series.accel_t_s.size()) start = std::min(start, series.accel_t_s[a.cut.first_kept]);
  const double max_gap = std::max({3 * angle_read_interval_s, 0.25 * dwell_s, timing.host_allowance_s});
  const std::string gap = AngleCoverageProblem(series.angle_t_s, start, series.accel_t_s.back(), max_gap);
  if (gap.empty()) return checked;
  check.passed = false;
  std::string why;
  if (!timing.encoder_error.empty())
    why = " — encoder reads failed (last: " + timing.encoder_error +
          "), so the angle checks cannot vouch for the stand while the samples were taken";
  else if (timing.longest_host_stall_s > timing.host_allowance_s)
    why = " — the host fell behind the block stream (its reading paused for " + Num(timing.longest_host_stall_s) +
          " s), so the angle checks cannot vouch for the stand while the samples were taken";
  else
    why =
        " — the encoder readings were late for the samples (the host fell behind the block stream), so the "
        "angle checks cannot vouch for the stand while the samples were taken";
  check.failures.push_back("encoders: " + gap + why);
  return checked;
}

}  // namespace standcal::checks
