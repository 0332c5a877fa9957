#pragma once
// The motion semantics every turntable protocol shares (docs/protocols.md
// §1 "Move sequence", §3 "Driver behaviour"), over an AxisController:
//  - a move is complete only when both encoders are within the deadband of
//    the targets (EPICS motor record RDBD), not on the controller's word;
//  - a move that stopped outside it is re-commanded `retries` times (RTRY),
//    then reported as a miss (MISS) with target, actual, error, deadband;
//  - fault / e-stop / limit during a move end it (kDeviceFault with the code);
//  - a move attempt is bounded by move_timeout_s (then the axes are stopped);
//  - enable / fault reset must show in the status within command_timeout_s;
//  - an abort hook and Stop() from another thread end any wait (kCancelled);
//  - a failed poll is polled again (max_poll_errors) only when it may pass
//    (the link, a busy controller); a protocol error, a refusal or a fatal
//    error ends the wait at once (docs/protocols.md §5, "Faults told apart").
#include <atomic>
#include <functional>
#include <mutex>
#include <string>

#include "standcal/drivers/axis_controller.hpp"

namespace standcal::drivers {

struct MotionOptions {
  double deadband_deg = 0.001;    // RDBD: both encoders within this of the target (modulo 360)
  int retries = 2;                // RTRY: re-commands of a move that ended outside the deadband
  double move_timeout_s = 120;    // per move attempt
  double command_timeout_s = 5;   // enable / fault reset must show in the status within this
  int poll_interval_ms = 50;      // status+encoder polling during a move
  int move_start_grace_ms = 250;  // a move not seen moving within this is judged on the encoders
  int max_poll_errors = 3;        // consecutive failed polls during a move before it fails
};

class MotionSupervisor {
 public:
  MotionSupervisor(AxisController& controller, MotionOptions options);

  Status Enable();
  Status Disable();
  Result<MoveReport> MoveTo(AnglePair target);
  // Safe from another thread: a MoveTo or wait in progress ends with kCancelled.
  Status Stop();
  // Clears e-stop (when set) and fault, then checks the bits cleared.
  Status ResetFault();
  // Commands home; waits for the homed flag (move_timeout_s).
  Status Home();
  void SetAbortCheck(std::function<bool()> should_abort);
  const MotionOptions& options() const { return o_; }

 private:
  bool Aborted(uint64_t stop_epoch) const;
  Result<TurntableStatus> WaitStatus(const char* what, const std::function<bool(const TurntableStatus&)>& done,
                                     double timeout_s);
  std::string FaultText(const TurntableStatus& s) const;
  std::string Where() const { return c_.Describe(); }

  AxisController& c_;
  MotionOptions o_;
  mutable std::mutex abort_mutex_;
  std::function<bool()> should_abort_;
  std::atomic<uint64_t> stop_epoch_{0};
};

}  // namespace standcal::drivers
