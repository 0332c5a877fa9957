#include "standcal/drivers/modbus_turntable.hpp"

#include "modbus_axis_controller.hpp"

namespace standcal::drivers {

ModbusTurntable::ModbusTurntable(TurntableOptions options)
    : ModbusTurntable(options, new ModbusAxisController(options)) {}

// `controller` is owned by SupervisedTurntable from here on; modbus_ keeps
// the typed view for the register access below.
ModbusTurntable::ModbusTurntable(TurntableOptions options, ModbusAxisController* controller)
    : SupervisedTurntable(std::unique_ptr<AxisController>(controller), options.Motion()),
      options_(std::move(options)),
      modbus_(controller) {}

ModbusTurntable::~ModbusTurntable() { Disconnect(); }

void ModbusTurntable::Disconnect() { modbus_->Disconnect(); }
bool ModbusTurntable::IsConnected() const { return modbus_->IsConnected(); }

Result<std::vector<uint16_t>> ModbusTurntable::ReadRegisters(uint16_t address, uint16_t count) {
  return modbus_->ReadRegisters(address, count);
}
Status ModbusTurntable::WriteRegisters(uint16_t address, const std::vector<uint16_t>& values) {
  return modbus_->WriteRegisters(address, values);
}
Status ModbusTurntable::WriteRegister(uint16_t address, uint16_t value) {
  return modbus_->WriteRegister(address, value);
}

}  // namespace standcal::drivers
