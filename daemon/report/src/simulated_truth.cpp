#include "standcal/report/simulated_truth.hpp"

#include <yaml-cpp/yaml.h>

#include <filesystem>

namespace standcal::report {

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

}  // namespace standcal::report
