#include "standcal/checks/dwell_checks.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>

namespace standcal::checks {

namespace {
std::string Num(double v) { return fmt::format("{:.3g}", v); }

// The smallest (arrival − counter time) over samples [from, to): the host
// can only add latency, so this lower envelope follows the block's own clock.
double MinLatency(const DwellTiming& t, size_t from, size_t to) {
  double m = INFINITY;
  for (size_t k = from; k < to; ++k)
    m = std::min(m, t.arrival_s[k] - double(uint32_t(t.counters[k] - t.counters[0])) / t.sample_rate_hz);
  return m;
}
}  // namespace

namespace {

// The samples of one gap (or of a whole dwell) by their cause, from the
// losses the stream recorded before the sample after the gap.
struct Causes {
  uint64_t overflowed = 0;  // host buffer overflow
  uint64_t invalid = 0;     // flagged invalid by the block's status bits
  uint64_t bad = 0;         // in frames that failed the integrity check
  uint64_t lost = 0;        // no trace: a counter gap (or, without a counter, inferred from arrival timing)
  uint64_t garbage_bytes = 0;
  void Add(const Causes& o) {
    overflowed += o.overflowed;
    invalid += o.invalid;
    bad += o.bad;
    lost += o.lost;
    garbage_bytes += o.garbage_bytes;
  }
};

// Each count is what the stream saw between two samples; a gap of `size`
// slots holds at most that many of each (a false sync failing its checksum
// inside garbage is a bad frame that took no slot).
Causes Split(uint64_t size, const drivers::LossesBefore& l) {
  Causes c;
  c.overflowed = std::min<uint64_t>(size, l.overflowed);
  c.invalid = std::min<uint64_t>(size - c.overflowed, l.invalid);
  c.bad = std::min<uint64_t>(size - c.overflowed - c.invalid, l.bad_frames);
  c.lost = size - c.overflowed - c.invalid - c.bad;
  c.garbage_bytes = c.lost > 0 ? l.garbage_bytes : 0;
  return c;
}

std::string Describe(const Causes& c, bool has_counter) {
  std::vector<std::string> parts;
  if (c.overflowed > 0)
    parts.push_back(std::to_string(c.overflowed) +
                    " dropped by the host's buffer (host buffer overflow: the host did not take the samples in "
                    "time; block.buffer_s)");
  if (c.invalid > 0) parts.push_back(std::to_string(c.invalid) + " flagged invalid by the block's status bits");
  if (c.bad > 0) parts.push_back(std::to_string(c.bad) + " in frames with a bad checksum (errors on the line)");
  if (c.lost > 0) {
    if (!has_counter)
      parts.push_back(std::to_string(c.lost) +
                      " missing by arrival timing (the format has no counter: fewer samples arrived than "
                      "block.sample_rate_hz says)");
    else if (c.garbage_bytes > 0)
      parts.push_back(std::to_string(c.lost) + " lost on the line (counter gap, with " +
                      std::to_string(c.garbage_bytes) +
                      " bytes of garbage in their place: frames damaged or cut short — a line error, or the port's "
                      "buffer overflowing)");
    else
      parts.push_back(std::to_string(c.lost) +
                      " not received at all (counter gap: the block did not send them, or whole frames were lost on "
                      "the line or in the port's buffer)");
  }
  std::string s;
  for (size_t i = 0; i < parts.size(); ++i) s += (i == 0 ? "" : i + 1 == parts.size() ? " and " : ", ") + parts[i];
  return s;
}

std::string Percent(double fraction) { return Num(100 * fraction) + " %"; }

}  // namespace

std::string StreamProblem(const DwellTiming& t, const settings::CheckOptions& checks) {
  const size_t n = t.counters.size();
  if (n < 2 || !(t.sample_rate_hz > 0) || t.arrival_s.size() != n) return "";
  const bool annotated = t.losses.size() == n;
  // Samples missing by the counter (docs/protocols.md §2: it counts every
  // sample), by cause, gap by gap; slots after the last sample are a gap at
  // the dwell's end.
  Causes total, longest_causes;
  uint64_t missing = 0, longest = 0;
  size_t gaps = 0;
  uint32_t longest_after = 0;
  auto gap = [&](uint64_t size, const drivers::LossesBefore& l, uint32_t after) {
    const Causes c = Split(size, l);
    total.Add(c);
    missing += size;
    ++gaps;
    if (size > longest) {
      longest = size;
      longest_causes = c;
      longest_after = after;
    }
  };
  for (size_t k = 1; k < n; ++k) {
    const uint32_t step = t.counters[k] - t.counters[k - 1];
    if (step == 1) continue;
    if (step == 0 || step > 0x80000000u)
      return "block stream: the sample counter went back from " + std::to_string(t.counters[k - 1]) + " to " +
             std::to_string(t.counters[k]) + " during the dwell (the block restarted?)";
    gap(step - 1, annotated ? t.losses[k] : drivers::LossesBefore{}, t.counters[k - 1]);
  }
  const uint64_t covered = uint64_t(uint32_t(t.counters[n - 1] - t.counters[0])) + 1;
  if (t.slots > covered) gap(t.slots - covered, t.trailing_losses, t.counters[n - 1]);
  const uint64_t slots = n + missing;
  if (total.invalid > 0)
    return "block stream: " + std::to_string(total.invalid) + (total.invalid == 1 ? " sample" : " samples") +
           " of the dwell flagged invalid by the block's status bits (block.format valid:) and dropped: "
           "a loss that depends on the signal (an over-range, a self-test) would bias the mean of the rest";
  const std::string longest_text =
      "the longest " + std::to_string(longest) + " after counter " + std::to_string(longest_after);
  if (double(missing) > checks.max_missing_fraction * double(slots))
    return "block stream: " + std::to_string(missing) + " of " + std::to_string(slots) +
           " samples missing in the dwell (" + Percent(double(missing) / double(slots)) +
           ", more than checks.max_missing_fraction " + Percent(checks.max_missing_fraction) + ") in " +
           std::to_string(gaps) + " gap" + (gaps == 1 ? "" : "s") + ", " + longest_text + ": " +
           Describe(total, t.has_counter);
  if (long(std::min<uint64_t>(longest, uint64_t(LONG_MAX))) > checks.max_gap_samples)
    return "block stream: a gap of " + std::to_string(longest) + " samples after counter " +
           std::to_string(longest_after) + " (more than checks.max_gap_samples " +
           std::to_string(checks.max_gap_samples) + "): " + Describe(longest_causes, t.has_counter);
  const double period = 1.0 / t.sample_rate_hz;
  const double max_silence = std::max(10 * period, t.host_allowance_s);
  // Without a counter the host's clock is all there is (a pause is a gap,
  // docs/protocols.md §4); with one, gaps are counted, not timed.
  if (!t.has_counter && t.longest_silence_s > max_silence)
    return "block stream: no sample for " + Num(t.longest_silence_s) + " s while the host was reading (allowed " +
           Num(max_silence) + " s): the block stopped sending";
  // Lateness: arrival − counter time. The host only adds latency, and
  // catches up after a stall of its own, so the lower envelope follows the
  // block's clock: a lasting step in it is the block pausing (its counter
  // stood still), a steady drift a block at another rate.
  if (n >= 6) {
    const double tolerance = 2 * t.host_allowance_s + 2 * period;
    if (t.has_counter) {
      // suffix[k]: the earliest any sample from k on arrived, relative to its
      // counter time. It jumps where every later sample is late by the same
      // amount: the block stood still there.
      auto latency = [&](size_t k) {
        return t.arrival_s[k] - double(uint32_t(t.counters[k] - t.counters[0])) * period;
      };
      std::vector<double> suffix(n);
      suffix[n - 1] = latency(n - 1);
      for (size_t k = n - 1; k-- > 0;) suffix[k] = std::min(suffix[k + 1], latency(k));
      double step = 0;
      size_t at = 0;
      for (size_t k = 1; k < n; ++k)
        if (suffix[k] - suffix[k - 1] > step) {
          step = suffix[k] - suffix[k - 1];
          at = k;
        }
      if (step > tolerance)
        return "block stream: the block stopped sending for about " + Num(step) + " s after counter " +
               std::to_string(t.counters[at - 1]) +
               " (its counter stood still: no sample is missing, but the samples after the pause arrived " + Num(step) +
               " s later than their counter times say; allowed " + Num(tolerance) + " s)";
    }
    const size_t third = n / 3;
    const double early = MinLatency(t, 0, third), late = MinLatency(t, n - third, n);
    const double span = double(uint32_t(t.counters[n - 1] - t.counters[0])) * period;
    const double drift = late - early;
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
  if (const std::string stream = StreamProblem(timing, checks); !stream.empty()) {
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
  else if (timing.longest_encoder_read_s > timing.host_allowance_s)
    why = " — the turntable answered slowly (an encoder read took " + Num(timing.longest_encoder_read_s) +
          " s), so the angle checks cannot vouch for the stand while the samples were taken";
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
