#pragma once
// ModbusTurntable: the two-axis turntable over Modbus TCP or RTU (libmodbus),
// with the register map from the config (docs/protocols.md §1).
// The register protocol is a ModbusAxisController; the motion semantics
// (deadband, retries, miss, abort, timeouts) are the MotionSupervisor shared
// with the command-set driver.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "standcal/drivers/motion_supervisor.hpp"
#include "standcal/drivers/register_map.hpp"
#include "standcal/drivers/turntable.hpp"
#include "standcal/drivers/turntable_options.hpp"

namespace standcal::drivers {

class ModbusAxisController;

class ModbusTurntable final : public Turntable {
 public:
  explicit ModbusTurntable(TurntableOptions options);
  ~ModbusTurntable() override;
  ModbusTurntable(const ModbusTurntable&) = delete;
  ModbusTurntable& operator=(const ModbusTurntable&) = delete;

  Status Connect() override;
  Status Enable() override;
  Result<MoveReport> MoveTo(AnglePair target) override;
  Result<EncoderReading> ReadAngles() override;
  Result<TurntableStatus> ReadStatus() override;
  // Writes the stop command. Safe to call from another thread during MoveTo,
  // which then ends with kCancelled.
  Status Stop() override;
  // Clears e-stop (command estop_reset) and fault (fault_reset), then checks the bits cleared.
  Status ResetFault() override;
  IoStats Stats() const override;
  std::string Describe() const override;

  Status Disable();
  Status Home();  // command home; waits for the homed bit (move_timeout_s)
  void Disconnect();
  bool IsConnected() const;

  // Cancellation hook, polled during MoveTo/Home/Enable/ResetFault waits and the
  // reconnect back-off; when it returns true the axes are stopped and the call
  // ends with kCancelled. It must be cheap and must not call this object.
  void SetAbortCheck(std::function<bool()> should_abort);

  // Raw holding-register access (diagnostics, simulator knobs). Same error
  // handling, statistics and reconnects as the other operations. WriteRegisters
  // always uses 0x10 (also for one register), WriteRegister 0x06.
  Result<std::vector<uint16_t>> ReadRegisters(uint16_t address, uint16_t count);
  Status WriteRegisters(uint16_t address, const std::vector<uint16_t>& values);
  Status WriteRegister(uint16_t address, uint16_t value);

  const TurntableOptions& options() const { return options_; }

 private:
  TurntableOptions options_;
  std::unique_ptr<ModbusAxisController> controller_;
  MotionSupervisor motion_;
};

}  // namespace standcal::drivers
