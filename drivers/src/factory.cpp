#include "standcal/drivers/factory.hpp"

#include "standcal/drivers/block_reader.hpp"
#include "standcal/drivers/command_turntable.hpp"
#include "standcal/drivers/modbus_turntable.hpp"

namespace standcal::drivers {

std::unique_ptr<Turntable> MakeTurntable(const TurntableOptions& options) {
  switch (options.protocol) {
    case TurntableProtocol::kCommand:
      return std::make_unique<CommandTurntable>(options);
    case TurntableProtocol::kModbus:
      break;
  }
  return std::make_unique<ModbusTurntable>(options);
}

std::unique_ptr<AccelerometerBlock> MakeBlock(const BlockOptions& options) {
  return std::make_unique<BlockReader>(std::make_unique<SerialBlock>(options), options.BufferSamples());
}

std::unique_ptr<AccelerometerBlock> MakeBlock(const BlockOptions& options, std::unique_ptr<ByteTransport> transport) {
  return std::make_unique<SerialBlock>(options, std::move(transport));
}

}  // namespace standcal::drivers
