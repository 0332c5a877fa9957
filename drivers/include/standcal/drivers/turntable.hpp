#pragma once
// The two-axis turntable, as the daemon sees it. Implemented by ModbusTurntable
// (drivers/: real controllers and standsim, which speaks Modbus) and by the
// in-process fake stand (sim/in_process_turntable.hpp, hardware.backend:
// fake). The run loop sees only this interface; drivers::MakeTurntable
// (factory.hpp) builds the configured one.
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "standcal/common/result.hpp"

namespace standcal::drivers {

struct AnglePair {
  double alpha_deg = 0;
  double beta_deg = 0;
};

struct EncoderReading {
  AnglePair angles;
  std::chrono::steady_clock::time_point time;  // when the reply arrived
};

struct TurntableStatus {
  bool enabled = false, moving = false, in_position = false, fault = false, estop = false, limit = false, homed = false;
  uint16_t fault_code = 0;
  uint16_t raw = 0;
};

// I/O statistics for the status display.
struct IoStats {
  uint64_t reads_ok = 0;
  uint64_t writes_ok = 0;
  uint64_t errors = 0;
  uint64_t reconnects = 0;
  double last_latency_ms = 0;
  double max_latency_ms = 0;
  std::string last_error;
};

struct MoveReport {
  AnglePair target;
  EncoderReading reached;
  int attempts = 0;  // 1 = reached on the first command
};

class Turntable {
 public:
  virtual ~Turntable() = default;
  virtual Status Connect() = 0;
  virtual Status Enable() = 0;
  // Moves both axes and blocks until the encoders are inside the deadband, the
  // retries are used up (kMissedTarget, message with target/actual/deadband), a
  // fault is reported (kDeviceFault), or the move timeout passes (kTimeout).
  virtual Result<MoveReport> MoveTo(AnglePair target) = 0;
  virtual Result<EncoderReading> ReadAngles() = 0;
  virtual Result<TurntableStatus> ReadStatus() = 0;
  virtual Status Stop() = 0;
  virtual Status ResetFault() = 0;
  virtual IoStats Stats() const = 0;
  virtual std::string Describe() const = 0;  // e.g. "modbus-tcp 127.0.0.1:1502 unit 1"
  // Cancellation hook, polled during long waits (a move, enable and fault
  // reset waits, reconnect back-off); when it returns true the axes are
  // stopped and the call ends with kCancelled. It must be cheap and must not
  // call this object. An implementation without long waits may ignore it.
  virtual void SetAbortCheck(std::function<bool()> should_abort) { (void)should_abort; }
};

}  // namespace standcal::drivers
