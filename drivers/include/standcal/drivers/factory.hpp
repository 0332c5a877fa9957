#pragma once
// The one place that chooses a device implementation for its options: the
// turntable's protocol (turntable.protocol: modbus | command) and the block's
// stream description (block.format) are chosen here, never by string
// comparisons elsewhere. The run loop and the hardware factory
// (daemon/hardware.hpp) call these and see only the interfaces; a new
// protocol is added here.
#include <memory>

#include "standcal/drivers/accelerometer_block.hpp"
#include "standcal/drivers/serial_block.hpp"
#include "standcal/drivers/turntable.hpp"
#include "standcal/drivers/turntable_options.hpp"

namespace standcal::drivers {

// ModbusTurntable for protocol modbus (TCP / RTU), CommandTurntable for
// protocol command (a command set described in YAML, over TCP or serial).
std::unique_ptr<Turntable> MakeTurntable(const TurntableOptions& options);
// The block the `block:` section describes, on the port it names, reading
// options.format (today's 22-byte frame by default), drained by a reader
// thread of its own into a buffer of block.buffer_s (BlockReader).
std::unique_ptr<AccelerometerBlock> MakeBlock(const BlockOptions& options);
// The same block protocol over a given byte transport (an in-process line,
// a test's transport), read synchronously in Poll() (no thread: the
// in-process fake stand advances its virtual clock as it is read);
// options.serial is then only descriptive.
std::unique_ptr<AccelerometerBlock> MakeBlock(const BlockOptions& options, std::unique_ptr<ByteTransport> transport);

}  // namespace standcal::drivers
