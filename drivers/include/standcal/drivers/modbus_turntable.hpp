#pragma once
// ModbusTurntable: the two-axis turntable over Modbus TCP or RTU (libmodbus),
// with the register map from the config (docs/protocols.md §1). The register
// protocol is a ModbusAxisController; the motion semantics (deadband,
// retries, miss, abort, timeouts) are the MotionSupervisor shared with the
// command-set driver (SupervisedTurntable).
#include <cstdint>
#include <string>
#include <vector>

#include "standcal/drivers/register_map.hpp"
#include "standcal/drivers/supervised_turntable.hpp"
#include "standcal/drivers/turntable_options.hpp"

namespace standcal::drivers {

class ModbusAxisController;

class ModbusTurntable final : public SupervisedTurntable {
 public:
  explicit ModbusTurntable(TurntableOptions options);
  ~ModbusTurntable() override;

  // Connect, Enable, MoveTo, ReadAngles, ReadStatus, Stop (safe from another
  // thread during MoveTo, which then ends with kCancelled), ResetFault (clears
  // e-stop and fault, then checks the bits cleared), Stats, Describe, Disable,
  // Home and SetAbortCheck (a hook polled during MoveTo/Home/Enable/ResetFault
  // waits and the reconnect back-off): SupervisedTurntable's.
  void Disconnect();
  bool IsConnected() const;

  // Raw holding-register access (diagnostics, simulator knobs). Same error
  // handling, statistics and reconnects as the other operations. WriteRegisters
  // always uses 0x10 (also for one register), WriteRegister 0x06.
  Result<std::vector<uint16_t>> ReadRegisters(uint16_t address, uint16_t count);
  Status WriteRegisters(uint16_t address, const std::vector<uint16_t>& values);
  Status WriteRegister(uint16_t address, uint16_t value);

  const TurntableOptions& options() const { return options_; }

 private:
  ModbusTurntable(TurntableOptions options, ModbusAxisController* controller);
  TurntableOptions options_;
  ModbusAxisController* modbus_;  // owned by SupervisedTurntable
};

}  // namespace standcal::drivers
