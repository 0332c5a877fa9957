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
Result<Hardware> MakeRealHardware(const settings::DaemonConfig& config) {
  Hardware h;
  h.clock = std::make_shared<SteadyWallClock>();
  h.turntable = drivers::MakeTurntable(config.turntable);
  h.block = drivers::MakeBlock(config.block);
  h.description = "real hardware";
  return h;
}
}  // namespace

Result<Hardware> MakeHardware(const settings::DaemonConfig& config, const std::string& run_dir) {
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

Status ConnectHardware(Hardware& h) {
  if (auto s = h.turntable->Connect(); !s.ok()) return s;
  if (auto s = h.turntable->Enable(); !s.ok()) return s;
  return h.block->Open();
}

std::vector<std::pair<std::string, double>> SimulatedTruth(const settings::DaemonConfig& config,
                                                           const std::string& run_dir) {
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
