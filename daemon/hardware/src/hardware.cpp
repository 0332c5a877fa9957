// The hardware factory's dispatch, the real backend and connecting. The simulated and fake backends are in
// hardware_simulated.cpp and hardware_fake.cpp.
#include "standcal/hardware/hardware.hpp"

#include <yaml-cpp/yaml.h>

#include <filesystem>

#include "hardware_backends.hpp"
#include "standcal/drivers/factory.hpp"

namespace standcal::hardware {

namespace {
Result<run::Hardware> MakeRealHardware(const settings::DaemonConfig& config) {
  run::Hardware h;
  h.clock = std::make_shared<SteadyWallClock>();
  h.turntable = drivers::MakeTurntable(config.turntable);
  h.block = drivers::MakeBlock(config.block);
  h.description = "real hardware";
  return h;
}
}  // namespace

std::string DescribeStand(const settings::DaemonConfig& config) {
  switch (config.hardware.backend) {
    case settings::Backend::kSimulated:
      return "stand: simulated (standsim, started by this process)";
    case settings::Backend::kFake:
      return "stand: the in-process fake";
    case settings::Backend::kReal:
      break;
  }
  const drivers::TurntableOptions& t = config.turntable;
  std::string stand;
  if (t.protocol == drivers::TurntableProtocol::kCommand)
    stand = t.command.Describe();
  else if (t.transport == drivers::ModbusTransport::kTcp)
    stand = "modbus-tcp " + t.tcp.host + ":" + std::to_string(t.tcp.port);
  else
    stand = "modbus-rtu " + t.rtu.device;
  return "stand: " + stand + ", block " + config.block.serial.device;
}

Result<run::Hardware> MakeHardware(const settings::DaemonConfig& config, const std::string& run_dir) {
  switch (config.hardware.backend) {
    case settings::Backend::kReal:
      return MakeRealHardware(config);
    case settings::Backend::kSimulated:
      return MakeSimulatedHardware(config, run_dir);
    case settings::Backend::kFake:
      return MakeFakeHardware(config, run_dir);
  }
  return MakeError(Error::Code::kInternal, "unknown hardware backend");
}

}  // namespace standcal::hardware
