#include "standcal/drivers/factory.hpp"

namespace standcal::drivers {

std::unique_ptr<Turntable> MakeTurntable(const TurntableOptions& options) {
  return std::make_unique<ModbusTurntable>(options);
}

std::unique_ptr<AccelerometerBlock> MakeBlock(const BlockOptions& options) {
  return std::make_unique<SerialBlock>(options);
}

std::unique_ptr<AccelerometerBlock> MakeBlock(const BlockOptions& options, std::unique_ptr<ByteTransport> transport) {
  return std::make_unique<SerialBlock>(options, std::move(transport));
}

}  // namespace standcal::drivers
