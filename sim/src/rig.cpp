#include "standcal/sim/rig.hpp"

#include <spdlog/spdlog.h>
#include <cmath>

namespace standcal::sim {

namespace {
constexpr double kDegToRad = M_PI / 180.0;
}

Rig::Rig(const SimOptions& o)
    : o_(o),
      errors_(ErrorsFromOptions(o_)),
      truth_(ComputeTruth(errors_)),
      stand_(o_.stand, o_.seed * 2 + 1),
      stream_(o_.block, errors_, o_.seed * 2 + 2) {}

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
  stream_.model().SetVibrationUntil(f.vibration_until_s);
}

void Rig::Step(std::vector<uint8_t>& out) {
  const double dt = o_.physics_step_s;
  ++steps_;
  t_ = StepTime(steps_);
  stand_.Step(dt);
  if (stand_.MovesCompleted() != moves_seen_) {
    moves_seen_ = stand_.MovesCompleted();
    stream_.model().MoveEnded(t_);
    stream_.MoveEnded(t_);
  }
  const double alpha = TurnedAlpha(errors_, stand_.EncoderTrueDeg(0) * kDegToRad);
  const double beta = TurnedBeta(errors_, stand_.EncoderTrueDeg(1) * kDegToRad);
  stream_.Advance(t_, alpha, beta, out);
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
  uint64_t n = 0;
  while (n < max_steps && StepTime(steps_ + 1) <= t_s + 1e-12) {
    Step(out);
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
      stream_.model().SetVibration(v);
      break;
    case reg::kExtraDriftUgS:
      stream_.model().SetExtraDrift(v, t_);
      break;
    case reg::kGarbageBytesS:
      stream_.SetGarbageRate(v);
      break;
    case reg::kDropFrames:
      stream_.DropFrames(v);
      break;
    case reg::kFreezeMs:
      stream_.Freeze(v, t_);
      break;
    case reg::kCreepMdegS:
      stand_.SetCreep(v);
      break;
    case reg::kOffsetUg:
      stream_.model().SetOffset(v);
      break;
    case reg::kOffsetNextPositionUg:
      stream_.model().SetOffsetNextPosition(v);
      break;
    case reg::kCorruptFrames:
      stream_.CorruptFrames(v);
      break;
    case reg::kAdcHoldNextPositionMs:
      stream_.HoldNextPosition(v);
      break;
    case reg::kAdcSaturateNextPositionMs:
      stream_.SaturateNextPosition(v);
      break;
    case reg::kBitErrorPpb:
      stream_.SetBitErrorRate(v * 1e-9);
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
