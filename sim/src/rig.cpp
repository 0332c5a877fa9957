#include "standcal/sim/rig.hpp"

#include <spdlog/spdlog.h>
#include <cmath>

namespace standcal::sim {

namespace {
constexpr double kDegToRad = M_PI / 180.0;
}

Rig::Rig(const SimOptions& o) : o_(o), stand_(o_.stand, o_.StandSeed()) {
  const size_t n = o_.BlockCount();
  errors_.reserve(n);
  truths_.reserve(n);
  streams_.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    errors_.push_back(ErrorsFromOptions(o_, i));
    truths_.push_back(ComputeTruth(errors_.back()));
    streams_.emplace_back(o_.Block(i), errors_.back(), o_.BlockSeed(i));
  }
}

void Rig::ApplyStartFaults() {
  const FaultOptions& f = o_.faults;
  const std::pair<int, uint16_t> init[] = {{reg::kResponseDelayMs, f.response_delay_ms},
                                           {reg::kDropRequests, f.drop_requests},
                                           {reg::kExceptionReplies, f.exception_replies},
                                           {reg::kCorruptCrc, f.corrupt_crc},
                                           {reg::kStallAxis, f.stall_axis},
                                           {reg::kStallMdeg, f.stall_mdeg},
                                           {reg::kEstop, f.estop ? uint16_t{1} : uint16_t{0}},
                                           {reg::kDriveFault, f.drive_fault ? uint16_t{1} : uint16_t{0}},
                                           {reg::kVibrationUg, f.vibration_ug},
                                           {reg::kExtraDriftUgS, f.extra_drift_ug_s},
                                           {reg::kGarbageBytesS, f.garbage_bytes_s},
                                           {reg::kDropFrames, f.drop_frames},
                                           {reg::kFreezeMs, f.freeze_ms},
                                           {reg::kCreepMdegS, f.creep_mdeg_s},
                                           {reg::kOffsetUg, f.offset_ug},
                                           {reg::kOffsetNextPositionUg, f.offset_next_position_ug},
                                           {reg::kCorruptFrames, f.corrupt_frames},
                                           {reg::kAdcHoldNextPositionMs, f.adc_hold_next_position_ms},
                                           {reg::kAdcSaturateNextPositionMs, f.adc_saturate_next_position_ms},
                                           {reg::kDisconnectMs, f.disconnect_ms},
                                           {reg::kRefuseMoves, f.refuse_moves},
                                           {reg::kFatalReplies, f.fatal_replies},
                                           {reg::kBitErrorPpb, f.bit_error_ppb}};
  for (const auto& [a, v] : init)
    if (v) ApplyKnob(a, v);
  for (BlockStream& s : streams_) s.model().SetVibrationUntil(f.vibration_until_s);
}

void Rig::Step(std::vector<std::vector<uint8_t>>& outs) {
  const double dt = o_.physics_step_s;
  ++steps_;
  t_ = StepTime(steps_);
  stand_.Step(dt);
  const bool move_ended = stand_.MovesCompleted() != moves_seen_;
  moves_seen_ = stand_.MovesCompleted();
  // Every block sits on the one fixture: the same angles turned (the stand's
  // errors are shared), each read through its own mounting and errors.
  const double alpha = TurnedAlpha(errors_[0], stand_.EncoderTrueDeg(0) * kDegToRad);
  const double beta = TurnedBeta(errors_[0], stand_.EncoderTrueDeg(1) * kDegToRad);
  for (size_t i = 0; i < streams_.size(); ++i) {
    BlockStream& s = streams_[i];
    if (move_ended) {
      s.model().MoveEnded(t_);
      s.MoveEnded(t_);
    }
    s.Advance(t_, alpha, beta, outs[i]);
  }
}

void Rig::ApplyDueSchedule() {
  const auto& sched = o_.faults.schedule;
  while (next_scheduled_ < sched.size() && sched[next_scheduled_].at_s <= t_) {
    const auto& e = sched[next_scheduled_++];
    const int r = FaultKnobRegister(e.knob);
    spdlog::warn("standsim: {} {} = {} at t = {:.3f} s (faults.schedule)", e.value ? "injecting" : "clearing", e.knob,
                 e.value, t_);
    if (r >= reg::kFirstSim) {
      ApplyKnob(r, e.value);
    } else {
      if (r == -3) stand_.Restart();
      if (owner_) owner_({r, std::max<uint16_t>(e.value, 1)});
    }
  }
}

uint64_t Rig::AdvanceTo(double t_s, std::vector<uint8_t>& out, uint64_t max_steps) {
  one_line_.resize(streams_.size());
  one_line_[0].swap(out);
  const uint64_t n = AdvanceTo(t_s, one_line_, max_steps);
  one_line_[0].swap(out);
  for (auto& bytes : one_line_) bytes.clear();
  return n;
}

uint64_t Rig::AdvanceTo(double t_s, std::vector<std::vector<uint8_t>>& outs, uint64_t max_steps) {
  outs.resize(streams_.size());
  uint64_t n = 0;
  while (n < max_steps && StepTime(steps_ + 1) <= t_s + 1e-12) {
    Step(outs);
    ++n;
    if (next_scheduled_ < o_.faults.schedule.size()) ApplyDueSchedule();
  }
  return n;
}

void Rig::ApplyKnob(int addr, uint16_t v) {
  knobs_[addr] = v;
  switch (addr) {
    case reg::kStallMdeg:
    case reg::kStallAxis:
      stand_.SetStall(knobs_[reg::kStallAxis] ? 1 : 0, knobs_[reg::kStallMdeg]);
      break;
    case reg::kEstop:
      if (v) stand_.TripEstop();
      break;
    case reg::kDriveFault:
      if (v) stand_.TripDriveFault();
      break;
    case reg::kVibrationUg:
      for (BlockStream& s : streams_) s.model().SetVibration(v);
      break;
    case reg::kExtraDriftUgS:
      for (BlockStream& s : streams_) s.model().SetExtraDrift(v, t_);
      break;
    case reg::kGarbageBytesS:
      for (BlockStream& s : streams_) s.SetGarbageRate(v);
      break;
    case reg::kDropFrames:
      for (BlockStream& s : streams_) s.DropFrames(v);
      break;
    case reg::kFreezeMs:
      for (BlockStream& s : streams_) s.Freeze(v, t_);
      break;
    case reg::kCreepMdegS:
      stand_.SetCreep(v);
      break;
    case reg::kOffsetUg:
      for (BlockStream& s : streams_) s.model().SetOffset(v);
      break;
    case reg::kOffsetNextPositionUg:
      for (BlockStream& s : streams_) s.model().SetOffsetNextPosition(v);
      break;
    case reg::kCorruptFrames:
      for (BlockStream& s : streams_) s.CorruptFrames(v);
      break;
    case reg::kAdcHoldNextPositionMs:
      for (BlockStream& s : streams_) s.HoldNextPosition(v);
      break;
    case reg::kAdcSaturateNextPositionMs:
      for (BlockStream& s : streams_) s.SaturateNextPosition(v);
      break;
    case reg::kBitErrorPpb:
      for (BlockStream& s : streams_) s.SetBitErrorRate(v * 1e-9);
      break;
    case reg::kResponseDelayMs:
    case reg::kDropRequests:
    case reg::kExceptionReplies:
    case reg::kCorruptCrc:
    case reg::kDisconnectMs:
      if (owner_) owner_({addr, v});
      break;
    default:
      break;
  }
}

}  // namespace standcal::sim
