#pragma once
// The Modbus side of ModbusTurntable (docs/protocols.md §1): libmodbus TCP or
// RTU, the register map, reconnects and error classification. Internal to
// the drivers library; the motion policy is MotionSupervisor's.
#include <chrono>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "standcal/drivers/axis_controller.hpp"
#include "standcal/drivers/io_stats_recorder.hpp"
#include "standcal/drivers/turntable_options.hpp"

typedef struct _modbus modbus_t;

namespace standcal::drivers {

class ModbusAxisController final : public AxisController {
 public:
  explicit ModbusAxisController(const TurntableOptions& options);
  ~ModbusAxisController() override;
  ModbusAxisController(const ModbusAxisController&) = delete;
  ModbusAxisController& operator=(const ModbusAxisController&) = delete;

  Status Connect() override;
  Status Command(MotionCommand command) override;
  Status CheckTarget(AnglePair target) const override;
  Status StartMove(AnglePair target) override;
  Result<ControllerState> ReadState() override;
  Result<EncoderReading> ReadAngles() override;
  Result<TurntableStatus> ReadStatus() override;
  bool ReportsEnabled() const override { return o_.registers.status_bits.enabled >= 0; }
  bool ReportsHomed() const override { return o_.registers.status_bits.homed >= 0; }
  std::string FaultCodeText(uint16_t code) const override;
  void SetAbortCheck(std::function<bool()> should_abort) override;
  IoStats Stats() const override { return stats_.Get(); }
  std::string Describe() const override;

  void Disconnect();
  bool IsConnected() const;
  Result<std::vector<uint16_t>> ReadRegisters(uint16_t address, uint16_t count);
  Status WriteRegisters(uint16_t address, const std::vector<uint16_t>& values);
  Status WriteRegister(uint16_t address, uint16_t value);

 private:
  Status EnsureConnected();
  Status ConnectOnce();
  void DropConnection();
  Error Fail(const std::string& what, int err);
  void RecordError(const Error& e) { stats_.Failed(e); }
  Status Read(uint16_t address, uint16_t count, uint16_t* out, std::chrono::steady_clock::time_point* when);
  // One register: 0x06 unless `multiple`; more: 0x10.
  Status Write(uint16_t address, const uint16_t* values, uint16_t count, bool multiple = false);
  void DrainIfDirty();
  // Reads the fields (address, words) in as few requests as the map allows.
  Status ReadFields(const std::vector<std::pair<uint16_t, int>>& fields, std::map<uint16_t, uint16_t>& regs,
                    std::chrono::steady_clock::time_point* when);
  std::string Where() const { return Describe(); }

  const TurntableOptions o_;
  mutable std::mutex io_mutex_;  // the libmodbus context: one request at a time
  modbus_t* ctx_ = nullptr;
  bool dirty_ = false;  // an RTU request failed: drain stale bytes before the next
  bool ever_connected_ = false;
  std::function<bool()> should_abort_;
  IoStatsRecorder stats_;
};

}  // namespace standcal::drivers
