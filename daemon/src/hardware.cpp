// The hardware factory's dispatch, the real backend, connecting, and the
// simulated truth for reports. The simulated and fake backends are in
// hardware_simulated.cpp and hardware_fake.cpp.
#include "standcal/daemon/hardware.hpp"

#include <yaml-cpp/yaml.h>

#include <filesystem>

#include "hardware_backends.hpp"
#include "standcal/drivers/factory.hpp"

namespace standcal::daemon {

namespace {
Result<Hardware> MakeRealHardware(const DaemonConfig& config) {
  Hardware h;
  h.clock = std::make_shared<SteadyWallClock>();
  h.turntable = drivers::MakeTurntable(config.turntable);
  h.block = drivers::MakeBlock(config.block);
  h.description = "real hardware";
  return h;
}
}  // namespace

std::string DescribeStand(const DaemonConfig& config) {
  switch (config.hardware.backend) {
    case Backend::kSimulated:
      return "stand: simulated (standsim, started by this process)";
    case Backend::kFake:
      return "stand: the in-process fake";
    case Backend::kReal:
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

Result<Hardware> MakeHardware(const DaemonConfig& config, const std::string& run_dir) {
  switch (config.hardware.backend) {
    case Backend::kReal:
      return MakeRealHardware(config);
    case Backend::kSimulated:
      return MakeSimulatedHardware(config, run_dir);
    case Backend::kFake:
      return MakeFakeHardware(config, run_dir);
  }
  return MakeError(Error::Code::kInternal, "unknown hardware backend");
}

Status ConnectHardware(Hardware& h) {
  // The block first: its port is taken exclusively (docs/protocols.md §3,
  // "One process per port"), so a second process on the same stand is
  // refused before it has said a word to the turntable — and, released, not
  // even a stop command reaches a stand another process drives.
  if (auto s = h.block->Open(); !s.ok()) {
    h.turntable.reset();
    return s;
  }
  if (auto s = h.turntable->Connect(); !s.ok()) return s;
  return h.turntable->Enable();
}

std::vector<std::pair<std::string, double>> SimulatedTruth(const DaemonConfig& config, const std::string& run_dir) {
  std::vector<std::pair<std::string, double>> truth;
  if (!config.hardware.Simulated()) return truth;
  try {
    const YAML::Node file = YAML::LoadFile((std::filesystem::path(run_dir) / "truth.yaml").string());
    const YAML::Node targets = file["targets"][estimator::ToString(config.plan.convention)];
    for (const auto& kv : targets) truth.push_back({kv.first.as<std::string>(), kv.second.as<double>()});
  } catch (const YAML::Exception&) {
    // No truth file (the simulator never started): the report has none.
  }
  return truth;
}

}  // namespace standcal::daemon
