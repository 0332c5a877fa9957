#include "standcal/drivers/modbus_turntable.hpp"

#include "modbus_axis_controller.hpp"

namespace standcal::drivers {

ModbusTurntable::ModbusTurntable(TurntableOptions options)
    : options_(std::move(options)),
      controller_(std::make_unique<ModbusAxisController>(options_)),
      motion_(*controller_, options_.Motion()) {}

ModbusTurntable::~ModbusTurntable() { Disconnect(); }

void ModbusTurntable::SetAbortCheck(std::function<bool()> should_abort) { motion_.SetAbortCheck(std::move(should_abort)); }
std::string ModbusTurntable::Describe() const { return controller_->Describe(); }
bool ModbusTurntable::IsConnected() const { return controller_->IsConnected(); }
IoStats ModbusTurntable::Stats() const { return controller_->Stats(); }
void ModbusTurntable::Disconnect() { controller_->Disconnect(); }
Status ModbusTurntable::Connect() { return controller_->Connect(); }

Result<std::vector<uint16_t>> ModbusTurntable::ReadRegisters(uint16_t address, uint16_t count) {
  return controller_->ReadRegisters(address, count);
}
Status ModbusTurntable::WriteRegisters(uint16_t address, const std::vector<uint16_t>& values) {
  return controller_->WriteRegisters(address, values);
}
Status ModbusTurntable::WriteRegister(uint16_t address, uint16_t value) {
  return controller_->WriteRegister(address, value);
}

Result<EncoderReading> ModbusTurntable::ReadAngles() { return controller_->ReadAngles(); }
Result<TurntableStatus> ModbusTurntable::ReadStatus() { return controller_->ReadStatus(); }
Status ModbusTurntable::Enable() { return motion_.Enable(); }
Status ModbusTurntable::Disable() { return motion_.Disable(); }
Status ModbusTurntable::Stop() { return motion_.Stop(); }
Status ModbusTurntable::ResetFault() { return motion_.ResetFault(); }
Status ModbusTurntable::Home() { return motion_.Home(); }
Result<MoveReport> ModbusTurntable::MoveTo(AnglePair target) { return motion_.MoveTo(target); }

}  // namespace standcal::drivers
