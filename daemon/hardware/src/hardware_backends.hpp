#pragma once
// The simulated backends of the hardware factory (hardware.hpp).
#include "standcal/hardware/hardware.hpp"

namespace standcal::hardware {

// standsim as a child process and the real drivers connected to it.
Result<run::Hardware> MakeSimulatedHardware(const settings::DaemonConfig& config, const std::string& run_dir);
// One name per configured block for messages (run::Hardware::block_names):
// "blocks[2] (serial A-2)", "block (serial SN-1)".
std::vector<std::string> BlockNames(const settings::DaemonConfig& config);
// simulator.yaml and truth.yaml in the run directory, for both simulated backends.
Status WriteSimulatorFiles(const settings::DaemonConfig& config, const std::string& run_dir, bool with_truth);

}  // namespace standcal::hardware
