#pragma once
// A Turntable made of a protocol's AxisController and the shared
// MotionSupervisor: what ModbusTurntable and CommandTurntable have in common
// (every Turntable operation, Disable, Home and the abort hook), written once.
#include <functional>
#include <memory>
#include <string>

#include "standcal/drivers/axis_controller.hpp"
#include "standcal/drivers/motion_supervisor.hpp"
#include "standcal/drivers/turntable.hpp"

namespace standcal::drivers {

class SupervisedTurntable : public Turntable {
 public:
  SupervisedTurntable(std::unique_ptr<AxisController> controller, MotionOptions motion);
  SupervisedTurntable(const SupervisedTurntable&) = delete;
  SupervisedTurntable& operator=(const SupervisedTurntable&) = delete;

  Status Connect() override;
  Status Enable() override;
  Result<MoveReport> MoveTo(AnglePair target) override;
  Result<EncoderReading> ReadAngles() override;
  Result<TurntableStatus> ReadStatus() override;
  // Sends the stop command. Safe to call from another thread during MoveTo,
  // which then ends with kCancelled.
  Status Stop() override;
  // Clears e-stop (command estop_reset) and fault (fault_reset), then checks the bits cleared.
  Status ResetFault() override;
  IoStats Stats() const override;
  std::string Describe() const override;

  Status Disable();
  Status Home();  // command home; waits for the homed bit (move_timeout_s)

  // Cancellation hook, polled during MoveTo/Home/Enable/ResetFault waits and the
  // reconnect back-off; when it returns true the axes are stopped and the call
  // ends with kCancelled. It must be cheap and must not call this object.
  void SetAbortCheck(std::function<bool()> should_abort) override;

 private:
  std::unique_ptr<AxisController> controller_;
  MotionSupervisor motion_;
};

}  // namespace standcal::drivers
