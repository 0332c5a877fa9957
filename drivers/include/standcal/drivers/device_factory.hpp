#pragma once
// The one place that turns parsed options into hardware drivers: the
// turntable's protocol (turntable.protocol: modbus | command) and the block's
// stream description (block.format) are chosen here, never by string
// comparisons elsewhere.
#include <memory>

#include "standcal/drivers/accelerometer_block.hpp"
#include "standcal/drivers/serial_block.hpp"
#include "standcal/drivers/turntable.hpp"
#include "standcal/drivers/turntable_options.hpp"

namespace standcal::drivers {

// ModbusTurntable for protocol modbus, CommandTurntable for protocol command.
std::unique_ptr<Turntable> MakeTurntable(const TurntableOptions& options);
// SerialBlock reading options.format (today's 22-byte frame by default).
std::unique_ptr<AccelerometerBlock> MakeBlock(const BlockOptions& options);

}  // namespace standcal::drivers
