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
  double sample_rate_hz = 0;       // block.sample_rate_hz
  // Longest time without a sample while the host kept reading (its loop never
  // paused longer than host_allowance_s): the block was silent.
  double longest_silence_s = 0;
  // Longest pause of the host's own reading loop (descheduled, a slow request).
  double longest_host_stall_s = 0;
  // Host timing the checks must allow: 50 ms of wall time × the time scale
  // (scheduling jitter; with the simulator at 200× that is 10 stand seconds).
  double host_allowance_s = 0;
  std::string encoder_error;  // the last failed encoder read, if any
};

// The block's part: "" when the samples are consecutive (counter +1 each),
// the stream never went silent for longer than max(10 sample periods,
// host_allowance_s), and they did not arrive measurably faster or slower
// than sample_rate_hz; else what the block did, with the numbers.
std::string StreamProblem(const DwellTiming& timing);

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
