#pragma once
// Check: what a dwell's raw data must satisfy besides the statistics of
// position_checks.hpp — the block's stream itself (consecutive samples, no
// silence, the configured rate) and encoder readings that cover the samples
// used. Pure functions on what acquisition recorded (acquire.cpp), so each
// fault is named for its side: the block's, or the host's.
#include <cstdint>
#include <string>
#include <vector>

#include "standcal/checks/position_checks.hpp"

namespace standcal::checks {

// How the dwell's samples arrived. Times are stand seconds from the dwell's
// start (host wall time × the time scale).
struct DwellTiming {
  std::vector<uint32_t> counters;  // the block's frame counters, in arrival order
  std::vector<double> arrival_s;   // when the host received each sample
  // Per sample (parallel to counters, or empty): what the stream lost just
  // before it — why the counter has a gap there.
  std::vector<drivers::LossesBefore> losses;
  // The format carries a counter. Without one the counters are the host's
  // count (missing samples inferred from arrival timing, docs/protocols.md §4).
  bool has_counter = true;
  // The dwell's length in sample slots by the counter (0: up to the last
  // sample). Slots after the last sample were lost at the dwell's end;
  // trailing_losses says why.
  uint64_t slots = 0;
  drivers::LossesBefore trailing_losses;
  double sample_rate_hz = 0;  // block.sample_rate_hz
  // Longest time without a sample while the host kept reading (its loop never
  // paused longer than host_allowance_s): the block was silent. Judged only
  // without a counter: with one, gaps are counted, not timed.
  double longest_silence_s = 0;
  // Longest pause of the host's own reading loop (descheduled, a slow request).
  double longest_host_stall_s = 0;
  // Host timing the checks must allow: 50 ms of wall time × the time scale
  // (scheduling jitter; with the simulator at 200× that is 10 stand seconds).
  double host_allowance_s = 0;
  std::string encoder_error;          // the last failed encoder read, if any
  double longest_encoder_read_s = 0;  // the slowest encoder read (a turntable slow to answer)
};

// The block's part: "" when the samples missing by the counter are within
// checks.max_missing_fraction and checks.max_gap_samples (none flagged
// invalid by the block), the block did not stop sending for longer than the
// host's timing can explain (with a counter: its samples arriving lastingly
// later than their counter times; without one: no sample for longer than
// max(10 sample periods, host_allowance_s)), and they did not arrive
// measurably faster or slower than sample_rate_hz; else what the block did,
// with the numbers and the cause of the losses: host buffer overflow, bad
// checksum, counter gap.
std::string StreamProblem(const DwellTiming& timing, const settings::CheckOptions& checks = settings::CheckOptions());

// Runs every check of one dwell: the statistics (CheckPosition), then the
// stream (StreamProblem), then — if the stream is fine — whether the encoder
// readings cover the samples the calibration uses (AngleCoverageProblem with
// a gap of max(3 read intervals, dwell / 4, host_allowance_s)), naming the
// host when its reading loop stalled. A failed check is a value (passed =
// false, failures); only malformed input is an error.
Result<PositionCheckResult> CheckDwell(const PositionSeries& series, const DwellTiming& timing,
                                       const settings::CheckOptions& checks, double angle_read_interval_s,
                                       double dwell_s);

}  // namespace standcal::checks
