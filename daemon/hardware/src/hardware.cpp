// The hardware factory's dispatch, the real backend and connecting. The simulated and fake backends are in
// hardware_simulated.cpp and hardware_fake.cpp.
#include "standcal/hardware/hardware.hpp"

#include <yaml-cpp/yaml.h>

#include <filesystem>

#include "hardware_backends.hpp"
#include "standcal/drivers/factory.hpp"

namespace standcal::hardware {

std::vector<std::string> BlockNames(const settings::DaemonConfig& config) {
  std::vector<std::string> names;
  for (const auto& b : config.blocks) names.push_back(b.key + " (serial " + b.serial + ")");
  return names;
}

namespace {
Result<run::Hardware> MakeRealHardware(const settings::DaemonConfig& config) {
  run::Hardware h;
  h.clock = std::make_shared<SteadyWallClock>();
  h.turntable = drivers::MakeTurntable(config.turntable);
  h.block = drivers::MakeBlock(config.block);
  for (size_t i = 1; i < config.blocks.size(); ++i)
    h.more_blocks.push_back(drivers::MakeBlock(config.blocks[i].device));
  h.block_names = BlockNames(config);
  h.description =
      config.blocks.size() > 1 ? "real hardware, " + std::to_string(config.blocks.size()) + " blocks" : "real hardware";
  return h;
}

// ", 3 blocks" with several blocks, else nothing (a simulated stand has no ports to list).
std::string BlockCount(const settings::DaemonConfig& config) {
  return config.blocks.size() > 1 ? ", " + std::to_string(config.blocks.size()) + " blocks" : "";
}
}  // namespace

std::string DescribeStand(const settings::DaemonConfig& config) {
  switch (config.hardware.backend) {
    case settings::Backend::kSimulated:
      return "stand: simulated (standsim, started by this process)" + BlockCount(config);
    case settings::Backend::kFake:
      return "stand: the in-process fake" + BlockCount(config);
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
  if (config.blocks.size() <= 1) return "stand: " + stand + ", block " + config.block.serial.device;
  // Several blocks: every port this process takes (ConnectHardware opens each).
  std::string ports = config.block.serial.device;
  for (size_t i = 1; i < config.blocks.size(); ++i) ports += ", " + config.blocks[i].device.serial.device;
  return "stand: " + stand + ", blocks " + ports;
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
