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

std::vector<std::pair<std::string, double>> SimulatedTruthOfBlock(const settings::DaemonConfig& config,
                                                                  const std::string& run_dir, size_t block) {
  std::vector<std::pair<std::string, double>> truth;
  if (!config.hardware.Simulated()) return truth;
  const estimator::Convention convention =
      block < config.blocks.size() ? config.blocks[block].plan.convention : config.plan.convention;
  try {
    const YAML::Node file = YAML::LoadFile((std::filesystem::path(run_dir) / "truth.yaml").string());
    const YAML::Node blocks = file["blocks"];
    YAML::Node entry;
    if (blocks.IsSequence()) {
      for (size_t k = 0; k < blocks.size() && !entry.IsMap(); ++k)
        if (blocks[k]["index"] && blocks[k]["index"].as<size_t>() == block) entry = blocks[k];
    } else if (block == 0) {
      entry = file;  // a single-block file of before `blocks:`
    }
    if (!entry.IsDefined() || !entry.IsMap()) return truth;
    for (const auto& kv : entry["targets"][estimator::ToString(convention)])
      truth.push_back({kv.first.as<std::string>(), kv.second.as<double>()});
  } catch (const YAML::Exception&) {
    truth.clear();  // no (readable) truth file: the report has none
  }
  return truth;
}

}  // namespace standcal::report
