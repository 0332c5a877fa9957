#pragma once
// The truth of a simulated run, for its report: the simulator writes its true
// target values into the run directory (truth.yaml, standcal/hardware); the
// report shows each estimate against it.
#include <string>
#include <utility>
#include <vector>

#include "standcal/settings/daemon_config.hpp"

namespace standcal::report {

// The simulated stand's true target values (MODEL.md §8) for the report,
// from the run directory's truth.yaml; empty for real hardware (or when the
// simulator never started).
std::vector<std::pair<std::string, double>> SimulatedTruth(const settings::DaemonConfig& config,
                                                           const std::string& run_dir);

// Block `block`'s true target values (0: the first; `blocks:` order of the
// configuration and of hardware.simulator.blocks) from truth.yaml's
// `blocks:` list, in the convention of that block's plan
// (config.blocks[block].plan, config.plan when the configuration lists none).
// A truth file written before `blocks:` (no list) has the first block's only
// at its top level. Empty for real hardware, without a truth file, or for a
// block the file does not list.
std::vector<std::pair<std::string, double>> SimulatedTruthOfBlock(const settings::DaemonConfig& config,
                                                                  const std::string& run_dir, size_t block);

}  // namespace standcal::report
