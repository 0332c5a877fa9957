#pragma once
// The one place that chooses a device implementation for its options. The
// run loop and the hardware factory (daemon/hardware.hpp) call these and see
// only the interfaces; a new protocol is added here.
#include <memory>

#include "standcal/drivers/accelerometer_block.hpp"
#include "standcal/drivers/modbus_turntable.hpp"
#include "standcal/drivers/serial_block.hpp"
#include "standcal/drivers/turntable.hpp"

namespace standcal::drivers {

// The turntable the `turntable:` section describes (today: Modbus TCP / RTU).
std::unique_ptr<Turntable> MakeTurntable(const TurntableOptions& options);
// The block the `block:` section describes, on the port it names.
std::unique_ptr<AccelerometerBlock> MakeBlock(const BlockOptions& options);
// The same block protocol over a given byte transport (an in-process line,
// a test's transport); options.serial is then only descriptive.
std::unique_ptr<AccelerometerBlock> MakeBlock(const BlockOptions& options, std::unique_ptr<ByteTransport> transport);

}  // namespace standcal::drivers
