#pragma once
// The low-level side of a two-axis turntable controller: one protocol's
// requests (Modbus registers, a vendor command set), without any motion
// policy. MotionSupervisor builds the Turntable semantics (deadband, retries,
// miss reporting, abort, timeouts) on top of it, the same for every protocol.
//
// Implementations serialise their requests internally: Command(kStop) may be
// called from another thread while a move is being polled.
#include <cstdint>
#include <functional>
#include <string>

#include "standcal/common/result.hpp"
#include "standcal/drivers/turntable.hpp"

namespace standcal::drivers {

enum class MotionCommand { kEnable, kDisable, kStop, kEstopReset, kFaultReset, kHome };
const char* ToString(MotionCommand c);  // "enable", "disable", "stop", "estop_reset", "fault_reset", "home"

// Status and both encoders, read together (one request where the protocol allows).
struct ControllerState {
  TurntableStatus status;
  EncoderReading reading;
};

class AxisController {
 public:
  virtual ~AxisController() = default;
  virtual Status Connect() = 0;
  // Errors say "command NAME: ..." (NAME as ToString).
  virtual Status Command(MotionCommand command) = 0;
  // kInvalidArgument ("alpha target: ...") when a target cannot be sent
  // (out of the protocol's range); nothing is sent.
  virtual Status CheckTarget(AnglePair target) const = 0;
  // Sends both targets and starts the move.
  virtual Status StartMove(AnglePair target) = 0;
  // True when StartMove returns only once the axes stopped (a SCPI *OPC?
  // after the move): the move is then judged at once, without a start grace.
  virtual bool StartMoveWaitsForMotion() const { return false; }
  virtual Result<ControllerState> ReadState() = 0;
  virtual Result<EncoderReading> ReadAngles() = 0;
  virtual Result<TurntableStatus> ReadStatus() = 0;
  // Whether the status has an enabled / homed flag at all.
  virtual bool ReportsEnabled() const = 0;
  virtual bool ReportsHomed() const = 0;
  virtual std::string FaultCodeText(uint16_t code) const = 0;
  // Polled by waits inside the controller (reconnect back-off).
  virtual void SetAbortCheck(std::function<bool()> should_abort) = 0;
  // From another thread (Stop()): ends a long wait inside the controller
  // (an operation-complete reply) with kCancelled, so the stop gets through.
  virtual void Interrupt() {}
  virtual IoStats Stats() const = 0;
  virtual std::string Describe() const = 0;
};

}  // namespace standcal::drivers
