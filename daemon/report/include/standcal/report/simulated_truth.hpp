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

}  // namespace standcal::report
