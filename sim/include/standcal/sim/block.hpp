#pragma once
// The simulated accelerometer block: exact readings (MODEL.md §8) plus white
// noise, thermal warm-up transients, slow drift, temperature; and the framed
// byte stream in the block's format (docs/protocols.md §2, §4) with its fault
// knobs (garbage bytes, dropped, corrupted frames, frozen stream). Pure computation stepped by the caller with
// sim time; not thread-safe.
#include <Eigen/Dense>

#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "standcal/drivers/block_frame.hpp"
#include "standcal/drivers/sample_encoder.hpp"
#include "standcal/sim/exact_model.hpp"
#include "standcal/sim/options.hpp"

namespace standcal::sim {

class BlockModel {
 public:
  BlockModel(const BlockOptions& options, const TrueErrors& errors, uint64_t seed);

  // The reading in m/s² at sim time t (s) for the physical angles turned (rad),
  // including noise and all time-dependent offsets. Draws new noise.
  Eigen::Vector3d Reading(double t, double alpha_turned, double beta_turned);
  // The deterministic part of the offsets at time t (warm-up, drift, knobs), m/s².
  Eigen::Vector3d Offset(double t) const;
  double TemperatureC(double t) const;
  // Converts a reading to counts (block.scale), clamped to int32.
  std::array<int32_t, 3> ToCounts(const Eigen::Vector3d& reading_m_s2) const;

  // A move ended at time t: re-triggers the after-move warm-up transient.
  void MoveEnded(double t) {
    move_end_t_ = t;
    position_offset_ug_ = pending_position_offset_ug_;
    pending_position_offset_ug_ = 0;
  }
  // Knob 109: vibration amplitude, µg (of ĝ), 0 = off.
  void SetVibration(double ug) { vibration_ug_ = ug; }
  // Vibration stops at this sim time (0: never); lets a test make exactly the
  // first positions of a run unstable (faults.vibration_until_s).
  void SetVibrationUntil(double t_s) { vibration_until_s_ = t_s; }
  // Knob 110: extra drift, µg/s, counted from time t; 0 removes it.
  void SetExtraDrift(double ug_per_s, double t);
  // Knob 115: a constant offset of N µg (of ĝ) on all three while set, 0 =
  // off. Set and cleared between two dwells it is a step no per-position check
  // can see (a block that slipped in its fixture and back, a bias jump): only
  // the consistency check after estimation can.
  void SetOffset(double ug) { offset_ug_ = ug; }
  // Knob 116: the same offset, from the end of the next move to the end of
  // the move after it — exactly one position's settle and dwell, whatever
  // the host's timing (0 cancels one not yet started).
  void SetOffsetNextPosition(double ug) { pending_position_offset_ug_ = ug; }

  const TrueErrors& errors() const { return e_; }

 private:
  BlockOptions o_;
  TrueErrors e_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Eigen::Vector3d vib_phase_;
  double move_end_t_ = -std::numeric_limits<double>::infinity();
  double vibration_ug_ = 0;
  double vibration_until_s_ = 0;
  double extra_drift_ug_s_ = 0, extra_drift_t0_ = 0;
  double offset_ug_ = 0;
  double position_offset_ug_ = 0, pending_position_offset_ug_ = 0;
};

struct BlockStreamStats {
  uint64_t samples = 0;           // samples taken (= counter increments)
  uint64_t frames_sent = 0;       // frames put into the byte stream
  uint64_t frames_dropped = 0;    // samples taken but not sent (knob 112)
  uint64_t garbage_bytes = 0;     // injected garbage bytes (knob 111)
  uint64_t frozen_samples = 0;    // sample instants skipped while frozen (knob 113)
  uint64_t frames_corrupted = 0;  // frames sent with a failing integrity check (knob 117)
  uint64_t bits_flipped = 0;      // bit errors put on the line (knob 124)
};

class BlockStream {
 public:
  BlockStream(const BlockOptions& options, const TrueErrors& errors, uint64_t seed, uint32_t first_counter = 0);

  // Emits every sample instant k / sample_rate in (last time, t] with the
  // given physical angles (rad); appends the bytes to `out`.
  void Advance(double t, double alpha_turned, double beta_turned, std::vector<uint8_t>& out);

  // Knobs (docs/protocols.md 111–113).
  void SetGarbageRate(double bytes_per_s) { garbage_rate_ = bytes_per_s; }
  void DropFrames(uint32_t n) { drop_remaining_ = n; }
  void Freeze(double ms, double now) { freeze_until_ = ms > 0 ? now + ms / 1000.0 : 0; }
  void CorruptFrames(uint32_t n) { corrupt_remaining_ = n; }
  // Knob 124: every bit put on the line (frames and garbage, 8 per byte) is
  // inverted with this probability, independently (a line's bit error rate).
  void SetBitErrorRate(double per_bit);
  uint32_t DropRemaining() const { return drop_remaining_; }
  uint32_t CorruptRemaining() const { return corrupt_remaining_; }
  // Knobs 118–119: from the end of the next move, for `ms` sim ms, the ADC
  // holds every channel's counts at their last value (a frozen converter:
  // frames and counter go on), or reads its positive limit on every channel
  // (saturated). One position's settle and dwell, whatever the host's timing.
  void HoldNextPosition(double ms) { pending_hold_ms_ = ms; }
  void SaturateNextPosition(double ms) { pending_saturate_ms_ = ms; }
  void MoveEnded(double t) {
    if (pending_hold_ms_ > 0) hold_until_ = t + pending_hold_ms_ / 1000.0;
    if (pending_saturate_ms_ > 0) saturate_until_ = t + pending_saturate_ms_ / 1000.0;
    pending_hold_ms_ = pending_saturate_ms_ = 0;
  }
  // Remaining freeze time at sim time t, ms (0 = not frozen).
  double FreezeRemainingMs(double t) const;

  BlockModel& model() { return model_; }
  const BlockStreamStats& stats() const { return stats_; }
  uint32_t counter() const { return counter_; }
  const drivers::RawFrame& last_frame() const { return last_frame_; }

 private:
  BlockOptions o_;
  BlockModel model_;
  std::mt19937_64 rng_;
  uint64_t next_k_ = 1;  // next sample instant index (t = k / rate)
  uint32_t counter_;
  double garbage_rate_ = 0, garbage_budget_ = 0, last_t_ = 0;
  uint32_t drop_remaining_ = 0;
  uint32_t corrupt_remaining_ = 0;
  double freeze_until_ = 0;
  drivers::SampleEncoder encoder_;
  double bit_error_rate_ = 0;
  uint64_t bits_to_next_error_ = 0;  // bits still correct before the next error (geometric)
  double pending_hold_ms_ = 0, pending_saturate_ms_ = 0;
  double hold_until_ = 0, saturate_until_ = 0;
  drivers::RawFrame last_frame_;
  BlockStreamStats stats_;
};

}  // namespace standcal::sim
