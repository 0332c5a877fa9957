#include "standcal/drivers/motion_supervisor.hpp"

#include <fmt/format.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "number_text.hpp"
#include "standcal/drivers/register_map.hpp"

namespace standcal::drivers {

using Clock = std::chrono::steady_clock;

namespace {
std::string Num(double v, int decimals) { return detail::FixedText(v, decimals); }
// A failed poll that may pass by polling again: the link, a busy controller.
bool Passing(Error::Code c) { return IsLinkError(c) || c == Error::Code::kBusy; }
std::string Angles(const AnglePair& a) { return detail::AnglesText(a); }
}  // namespace

const char* ToString(MotionCommand c) {
  switch (c) {
    case MotionCommand::kEnable:
      return "enable";
    case MotionCommand::kDisable:
      return "disable";
    case MotionCommand::kStop:
      return "stop";
    case MotionCommand::kEstopReset:
      return "estop_reset";
    case MotionCommand::kFaultReset:
      return "fault_reset";
    case MotionCommand::kHome:
      return "home";
  }
  return "?";
}

MotionSupervisor::MotionSupervisor(AxisController& controller, MotionOptions options) : c_(controller), o_(options) {}

void MotionSupervisor::SetAbortCheck(std::function<bool()> should_abort) {
  {
    std::lock_guard lock(abort_mutex_);
    should_abort_ = should_abort;
  }
  c_.SetAbortCheck(std::move(should_abort));
}

bool MotionSupervisor::Aborted(uint64_t stop_epoch) const {
  if (stop_epoch_.load() != stop_epoch) return true;
  std::function<bool()> f;
  {
    std::lock_guard lock(abort_mutex_);
    f = should_abort_;
  }
  return f && f();
}

std::string MotionSupervisor::FaultText(const TurntableStatus& s) const {
  std::string bits;
  if (s.fault) bits += "fault ";
  if (s.estop) bits += "e-stop ";
  if (s.limit) bits += "limit ";
  return bits + "(fault code " + std::to_string(s.fault_code) + ": " + c_.FaultCodeText(s.fault_code) + ")";
}

Result<TurntableStatus> MotionSupervisor::WaitStatus(const char* what,
                                                     const std::function<bool(const TurntableStatus&)>& done,
                                                     double timeout_s) {
  const uint64_t epoch = stop_epoch_.load();
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  int errors = 0;
  while (true) {
    auto st = c_.ReadStatus();
    if (st.ok()) {
      errors = 0;
      if (done(*st)) return st;
    } else if (!Passing(st.error().code) || ++errors > o_.max_poll_errors) {
      return st.error();  // a protocol error or a refusal does not pass by polling again
    }
    if (Clock::now() >= deadline) {
      std::string msg = Where() + ": " + what + " not reached within " + Num(timeout_s, 1) + " s";
      if (st.ok()) {
        msg += fmt::format(" (status 0x{:04x}", st->raw) + ", fault code " + std::to_string(st->fault_code) + " " +
               c_.FaultCodeText(st->fault_code) + ")";
      }
      return MakeError(Error::Code::kTimeout, msg);
    }
    if (Aborted(epoch)) return MakeError(Error::Code::kCancelled, Where() + ": " + what + ": cancelled");
    std::this_thread::sleep_for(std::chrono::milliseconds(o_.poll_interval_ms));
  }
}

Status MotionSupervisor::Enable() {
  auto st = c_.ReadStatus();
  if (!st.ok()) return st.error();
  if (st->fault || st->estop)
    return MakeError(Error::Code::kDeviceFault,
                     Where() + ": cannot enable: " + FaultText(*st) + "; reset the fault first");
  if (auto s = c_.Command(MotionCommand::kEnable); !s.ok()) return s;
  if (!c_.ReportsEnabled()) return OkStatus();
  auto r = WaitStatus(
      "enabled bit", [](const TurntableStatus& s) { return s.enabled || s.fault || s.estop; }, o_.command_timeout_s);
  if (!r.ok()) return r.error();
  if (r->fault || r->estop) return MakeError(Error::Code::kDeviceFault, Where() + ": enable failed: " + FaultText(*r));
  return OkStatus();
}

Status MotionSupervisor::Disable() { return c_.Command(MotionCommand::kDisable); }

Status MotionSupervisor::Stop() {
  ++stop_epoch_;
  c_.Interrupt();  // a move waiting for its operation-complete reply lets the stop through
  return c_.Command(MotionCommand::kStop);
}

Status MotionSupervisor::ResetFault() {
  auto st = c_.ReadStatus();
  if (!st.ok()) return st.error();
  if (st->estop)
    if (auto s = c_.Command(MotionCommand::kEstopReset); !s.ok()) return s;
  if (auto s = c_.Command(MotionCommand::kFaultReset); !s.ok()) return s;
  auto r = WaitStatus(
      "fault reset", [](const TurntableStatus& s) { return !s.fault && !s.estop; }, o_.command_timeout_s);
  if (!r.ok()) {
    if (r.error().code == Error::Code::kTimeout) {
      auto now = c_.ReadStatus();
      return MakeError(Error::Code::kDeviceFault,
                       Where() + ": fault persists after reset" + (now.ok() ? ": " + FaultText(*now) : ""));
    }
    return r.error();
  }
  return OkStatus();
}

Status MotionSupervisor::Home() {
  if (auto s = c_.Command(MotionCommand::kHome); !s.ok()) return s;
  if (!c_.ReportsHomed()) return OkStatus();
  auto r = WaitStatus(
      "homed", [](const TurntableStatus& s) { return (s.homed && !s.moving) || s.fault || s.estop; },
      o_.move_timeout_s);
  if (!r.ok()) {
    if (r.error().code == Error::Code::kCancelled || r.error().code == Error::Code::kTimeout)
      (void)c_.Command(MotionCommand::kStop);
    return r.error();
  }
  if (r->fault || r->estop) return MakeError(Error::Code::kDeviceFault, Where() + ": homing failed: " + FaultText(*r));
  return OkStatus();
}

Result<MoveReport> MotionSupervisor::MoveTo(AnglePair target) {
  const uint64_t epoch = stop_epoch_.load();
  const double db = o_.deadband_deg;
  if (!std::isfinite(target.alpha_deg) || !std::isfinite(target.beta_deg))
    return MakeError(Error::Code::kInvalidArgument, "move target " + Angles(target) + " is not finite");
  if (auto s = c_.CheckTarget(target); !s.ok()) return s.error();

  auto first = c_.ReadState();
  if (!first.ok()) return first.error();
  if (first->status.fault || first->status.estop)
    return MakeError(Error::Code::kDeviceFault,
                     Where() + ": cannot move: " + FaultText(first->status) + "; ResetFault() first");
  if (c_.ReportsEnabled() && !first->status.enabled)
    return MakeError(Error::Code::kDeviceFault, Where() + ": cannot move: axes are not enabled (Enable() first)");

  auto stop_quietly = [&] { (void)c_.Command(MotionCommand::kStop); };
  EncoderReading last = first->reading;
  const int attempts = o_.retries + 1;
  for (int attempt = 1; attempt <= attempts; ++attempt) {
    if (Aborted(epoch)) {
      stop_quietly();
      return MakeError(Error::Code::kCancelled, Where() + ": move to " + Angles(target) + " cancelled");
    }
    if (auto s = c_.StartMove(target); !s.ok()) return s.error();
    const auto t0 = Clock::now();
    const auto grace = std::chrono::milliseconds(o_.move_start_grace_ms);
    const auto timeout = std::chrono::duration<double>(o_.move_timeout_s);
    // A controller that answered the move only when the axes stopped has
    // been seen through the whole motion: judge it on the first poll.
    bool seen_moving = c_.StartMoveWaitsForMotion();
    int errors = 0;
    while (true) {
      std::this_thread::sleep_for(std::chrono::milliseconds(o_.poll_interval_ms));
      if (Aborted(epoch)) {
        stop_quietly();
        return MakeError(Error::Code::kCancelled,
                         Where() + ": move to " + Angles(target) + " cancelled at " + Angles(last.angles));
      }
      const auto elapsed = Clock::now() - t0;
      auto p = c_.ReadState();
      if (!p.ok()) {
        if (!Passing(p.error().code)) {
          stop_quietly();
          return MakeError(p.error().code, "move to " + Angles(target) + ": " + p.error().message);
        }
        if (++errors > o_.max_poll_errors) {
          stop_quietly();
          return MakeError(p.error().code, "move to " + Angles(target) + ": " + std::to_string(errors) +
                                               " polls failed in a row; last: " + p.error().message);
        }
        if (elapsed > timeout) {
          stop_quietly();
          return MakeError(Error::Code::kTimeout, "move to " + Angles(target) + " not finished after " +
                                                      Num(o_.move_timeout_s, 1) +
                                                      " s; last poll: " + p.error().message);
        }
        continue;
      }
      errors = 0;
      last = p->reading;
      const TurntableStatus& st = p->status;
      if (st.fault || st.estop || st.limit)
        return MakeError(Error::Code::kDeviceFault, Where() + ": move to " + Angles(target) + " stopped by " +
                                                        FaultText(st) + " at " + Angles(last.angles));
      if (st.moving) seen_moving = true;
      const double ea = AngleErrorDeg(last.angles.alpha_deg, target.alpha_deg);
      const double eb = AngleErrorDeg(last.angles.beta_deg, target.beta_deg);
      const bool in_deadband = std::fabs(ea) <= db && std::fabs(eb) <= db;
      const bool settled = !st.moving && (seen_moving || elapsed >= grace);
      if (!st.moving && in_deadband && (settled || st.in_position)) return MoveReport{target, last, attempt};
      if (settled) break;  // stopped outside the deadband: re-command
      if (elapsed > timeout) {
        stop_quietly();
        return MakeError(Error::Code::kTimeout, Where() + ": move to " + Angles(target) + " not finished after " +
                                                    Num(o_.move_timeout_s, 1) + " s (attempt " +
                                                    std::to_string(attempt) + "); at " + Angles(last.angles) +
                                                    (st.moving ? ", still moving" : ""));
      }
    }
  }
  const double ea = AngleErrorDeg(last.angles.alpha_deg, target.alpha_deg);
  const double eb = AngleErrorDeg(last.angles.beta_deg, target.beta_deg);
  return MakeError(Error::Code::kMissedTarget,
                   Where() + ": missed target after " + std::to_string(attempts) + " attempt" +
                       (attempts == 1 ? "" : "s") + ": target " + Angles(target) + ", actual " + Angles(last.angles) +
                       ", error (" + Num(ea, 4) + ", " + Num(eb, 4) + ") deg, deadband " + Num(db, 4) + " deg");
}

}  // namespace standcal::drivers
