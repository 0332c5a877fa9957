#include "standcal/sim/in_process_devices.hpp"

#include <fmt/format.h>
#include <cmath>
#include <cstdio>

#include "standcal/drivers/register_map.hpp"

namespace standcal::sim {

namespace {
std::string Deg(double v, int precision = 4) { return fmt::format("{:.{}f}", v, precision); }
std::string Angles(const drivers::AnglePair& a) { return "(" + Deg(a.alpha_deg) + ", " + Deg(a.beta_deg) + ") deg"; }
std::string FaultText(const drivers::TurntableStatus& s) {
  std::string bits;
  if (s.fault) bits += "fault ";
  if (s.estop) bits += "e-stop ";
  if (s.limit) bits += "limit ";
  return bits + "(fault code " + std::to_string(s.fault_code) + ": " + drivers::FaultCodeText(s.fault_code) + ")";
}
}  // namespace

InProcessTurntable::InProcessTurntable(std::shared_ptr<InProcessRig> rig, drivers::TurntableOptions options)
    : rig_(std::move(rig)), o_(std::move(options)) {}

Status InProcessTurntable::Exchange(const char* what) {
  Status s = rig_->Exchange(WallSeconds(o_.response_timeout_s), what);
  if (s.ok()) {
    ++stats_.reads_ok;
    stats_.last_latency_ms = InProcessRig::kRequestLatencyS * 1000;
    stats_.max_latency_ms = std::max(stats_.max_latency_ms, stats_.last_latency_ms);
  } else {
    ++stats_.errors;
    stats_.last_error = std::string(ToString(s.error().code)) + ": " + s.error().message;
  }
  return s;
}

Status InProcessTurntable::Connect() { return Exchange("connect"); }

Status InProcessTurntable::Command(uint16_t code, const char* name) {
  if (auto s = Exchange(name); !s.ok()) return s;
  const std::string why = rig_->rig().stand().Command(code);
  if (!why.empty())
    return MakeError(Error::Code::kRefused,
                     std::string("in-process stand: command ") + name + ": refused (" + why + ")");
  return OkStatus();
}

drivers::AnglePair InProcessTurntable::Encoders() {
  Stand& stand = rig_->rig().stand();
  return {stand.ReadEncoderCounts(0) / kCountsPerDegree, stand.ReadEncoderCounts(1) / kCountsPerDegree};
}

Result<drivers::EncoderReading> InProcessTurntable::ReadAngles() {
  if (auto s = Exchange("read encoders"); !s.ok()) return s.error();
  drivers::EncoderReading r;
  r.angles = Encoders();
  r.time = rig_->clock().Now();
  return r;
}

Result<drivers::TurntableStatus> InProcessTurntable::ReadStatus() {
  if (auto s = Exchange("read status"); !s.ok()) return s.error();
  const Stand& stand = rig_->rig().stand();
  return drivers::DecodeStatus(stand.StatusWord(), stand.FaultCode(), drivers::StatusBits{});
}

Result<drivers::TurntableStatus> InProcessTurntable::WaitStatus(
    const char* what, const std::function<bool(const drivers::TurntableStatus&)>& done) {
  WallClock& clock = rig_->clock();
  const WallTime deadline = clock.Now() + WallSeconds(o_.command_timeout_s);
  int errors = 0;
  while (true) {
    auto st = ReadStatus();
    if (st.ok()) {
      errors = 0;
      if (done(*st)) return st;
    } else if (++errors > o_.max_poll_errors) {
      return st.error();
    }
    if (clock.Now() >= deadline)
      return MakeError(Error::Code::kTimeout, std::string("in-process stand: ") + what + " not reached within " +
                                                  Deg(o_.command_timeout_s, 1) + " s");
    if (Aborted()) return MakeError(Error::Code::kCancelled, std::string("in-process stand: ") + what + ": cancelled");
    clock.SleepFor(WallSeconds(o_.poll_interval_ms / 1000.0));
  }
}

Status InProcessTurntable::Enable() {
  auto st = ReadStatus();
  if (!st.ok()) return st.error();
  if (st->fault || st->estop)
    return MakeError(Error::Code::kDeviceFault,
                     "in-process stand: cannot enable: " + FaultText(*st) + "; reset the fault first");
  if (auto s = Command(commands::kEnable, "enable"); !s.ok()) return s;
  auto r = WaitStatus("enabled bit", [](const drivers::TurntableStatus& s) { return s.enabled || s.fault || s.estop; });
  if (!r.ok()) return r.error();
  if (r->fault || r->estop)
    return MakeError(Error::Code::kDeviceFault, "in-process stand: enable failed: " + FaultText(*r));
  return OkStatus();
}

Status InProcessTurntable::Stop() { return Command(commands::kStop, "stop"); }

Status InProcessTurntable::ResetFault() {
  auto st = ReadStatus();
  if (!st.ok()) return st.error();
  if (st->estop)
    if (auto s = Command(commands::kEstopReset, "estop_reset"); !s.ok()) return s;
  if (auto s = Command(commands::kFaultReset, "fault_reset"); !s.ok()) return s;
  auto r = WaitStatus("fault reset", [](const drivers::TurntableStatus& s) { return !s.fault && !s.estop; });
  if (!r.ok() && r.error().code == Error::Code::kTimeout)
    return MakeError(Error::Code::kDeviceFault, "in-process stand: fault persists after reset");
  if (!r.ok()) return r.error();
  return OkStatus();
}

// The controller semantics of docs/protocols.md §1, as ModbusTurntable
// implements them for a real controller: complete only inside the deadband,
// `retries` re-commands of a move that stopped outside it, then a miss with
// the numbers; a fault, e-stop or limit ends the move.
Result<drivers::MoveReport> InProcessTurntable::MoveTo(drivers::AnglePair target) {
  if (!std::isfinite(target.alpha_deg) || !std::isfinite(target.beta_deg))
    return MakeError(Error::Code::kInvalidArgument, "move target " + Angles(target) + " is not finite");
  WallClock& clock = rig_->clock();
  auto first = ReadStatus();
  if (!first.ok()) return first.error();
  if (first->fault || first->estop)
    return MakeError(Error::Code::kDeviceFault,
                     "in-process stand: cannot move: " + FaultText(*first) + "; ResetFault() first");
  if (!first->enabled)
    return MakeError(Error::Code::kDeviceFault, "in-process stand: cannot move: axes are not enabled (Enable() first)");
  const auto stop_quietly = [&] { (void)Command(commands::kStop, "stop"); };
  drivers::AnglePair last = Encoders();
  const double db = o_.deadband_deg;
  const int attempts = o_.retries + 1;
  for (int attempt = 1; attempt <= attempts; ++attempt) {
    if (Aborted()) {
      stop_quietly();
      return MakeError(Error::Code::kCancelled, "in-process stand: move to " + Angles(target) + " cancelled");
    }
    if (auto s = Exchange("write targets"); !s.ok()) return s.error();
    Stand& stand = rig_->rig().stand();
    stand.SetTargetCounts(0, int32_t(std::llround(target.alpha_deg * kCountsPerDegree)));
    stand.SetTargetCounts(1, int32_t(std::llround(target.beta_deg * kCountsPerDegree)));
    if (auto s = Command(commands::kMove, "move"); !s.ok()) return s.error();
    const WallTime t0 = clock.Now();
    bool seen_moving = false;
    int errors = 0;
    while (true) {
      clock.SleepFor(WallSeconds(o_.poll_interval_ms / 1000.0));
      if (Aborted()) {
        stop_quietly();
        return MakeError(Error::Code::kCancelled,
                         "in-process stand: move to " + Angles(target) + " cancelled at " + Angles(last));
      }
      const WallSeconds elapsed = clock.Since(t0);
      auto st = ReadStatus();
      if (!st.ok()) {
        if (++errors > o_.max_poll_errors) {
          stop_quietly();
          return MakeError(st.error().code, "move to " + Angles(target) + ": " + std::to_string(errors) +
                                                " polls failed in a row; last: " + st.error().message);
        }
        continue;
      }
      errors = 0;
      last = Encoders();
      if (st->fault || st->estop || st->limit)
        return MakeError(Error::Code::kDeviceFault, "in-process stand: move to " + Angles(target) + " stopped by " +
                                                        FaultText(*st) + " at " + Angles(last));
      if (st->moving) seen_moving = true;
      const bool in_deadband = std::fabs(drivers::AngleErrorDeg(last.alpha_deg, target.alpha_deg)) <= db &&
                               std::fabs(drivers::AngleErrorDeg(last.beta_deg, target.beta_deg)) <= db;
      const bool settled = !st->moving && (seen_moving || elapsed.count() * 1000 >= o_.move_start_grace_ms);
      if (!st->moving && in_deadband && (settled || st->in_position)) {
        drivers::MoveReport report;
        report.target = target;
        report.reached = {last, clock.Now()};
        report.attempts = attempt;
        return report;
      }
      if (settled) break;
      if (elapsed.count() > o_.move_timeout_s) {
        stop_quietly();
        return MakeError(Error::Code::kTimeout, "in-process stand: move to " + Angles(target) + " not finished after " +
                                                    Deg(o_.move_timeout_s, 1) + " s; at " + Angles(last));
      }
    }
  }
  const double ea = drivers::AngleErrorDeg(last.alpha_deg, target.alpha_deg);
  const double eb = drivers::AngleErrorDeg(last.beta_deg, target.beta_deg);
  return MakeError(Error::Code::kMissedTarget, "in-process stand: missed target after " + std::to_string(attempts) +
                                                   " attempt" + (attempts == 1 ? "" : "s") + ": target " +
                                                   Angles(target) + ", actual " + Angles(last) + ", error (" + Deg(ea) +
                                                   ", " + Deg(eb) + ") deg, deadband " + Deg(db) + " deg");
}

Result<size_t> InProcessSerialLine::Read(uint8_t* buf, size_t size, std::chrono::milliseconds timeout) {
  if (!rig_->LineOpen(block_)) return MakeError(Error::Code::kNotConnected, "in-process block line is not open");
  rig_->CatchUp();
  if (rig_->LineAvailable(block_) == 0 && !rig_->LineHungUp(block_)) {
    rig_->clock().SleepFor(WallSeconds(timeout.count() / 1000.0));
    rig_->CatchUp();
  }
  if (rig_->LineHungUp(block_) || !rig_->LineOpen(block_))
    return MakeError(Error::Code::kIo, "in-process block line: hang-up (the port went away)");
  return rig_->ReadLine(buf, size, block_);
}

Status InProcessSerialLine::Write(const uint8_t*, size_t, std::chrono::milliseconds) {
  return MakeError(Error::Code::kInvalidArgument, "the block's line is receive-only");
}

Status InProcessSerialLine::Flush() {
  rig_->DiscardLine(block_);
  return OkStatus();
}

}  // namespace standcal::sim
