#pragma once
// Missing samples of a stream without a sample counter, inferred from arrival
// times against the nominal rate (docs/protocols.md §4, "Blocks without a
// counter"). Pure: the caller passes host times in seconds.
//
// After each batch of samples (one read) the deficit
//   D = (t - t_anchor) * rate - samples since the anchor
// is the number of samples that should have arrived but did not. Without a
// loss D stays in [0, 1) (where the read falls between two samples), plus
// latency jitter; each lost sample adds 1 for good, while a sample delayed in
// transit raises D only until it arrives. So a deficit is counted only when
// D has stayed >= 0.75 for `confirm_s` and at least kConfirmBatches reads
// (its smallest value over that time, rounded, is the count: the smallest
// value is the read that fell right after a sample). The anchor moves to any
// batch that arrives early (D < 0: the device's clock is a little fast, or
// the anchor batch was late) and, every `confirm_s` without a deficit, to
// absorb a device clock a little slow.
#include <cstdint>

namespace standcal::drivers {

class ArrivalGapDetector {
 public:
  // rate_hz: nominal samples per second of host time (> 0); confirm_s > 0.
  ArrivalGapDetector(double rate_hz, double confirm_s) : rate_(rate_hz), confirm_s_(confirm_s) {}
  // `n` samples arrived by host time `t` (seconds, non-decreasing). Returns
  // the samples newly confirmed missing (0 most of the time).
  uint64_t Arrived(double t, uint64_t n);
  // Forget the anchor (the next batch starts a new sequence).
  void Reset() { anchored_ = false; }

  static constexpr double kThreshold = 0.75;  // samples
  static constexpr int kConfirmBatches = 16;

 private:
  double rate_, confirm_s_;
  bool anchored_ = false;
  double anchor_t_ = 0;   // host time of the anchor batch
  double since_ = 0;      // samples (received + confirmed missing) since the anchor
  bool pending_ = false;  // D has been >= kThreshold since pending_t_
  double pending_t_ = 0, pending_min_ = 0;
  int pending_batches_ = 0;
  double quiet_since_ = 0;  // last re-anchor or gap
};

}  // namespace standcal::drivers
