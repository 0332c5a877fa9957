#pragma once
// `hardware:` — which stand and block a run talks to (docs/daemon.md §6):
//   real       the `turntable:` and `block:` sections' devices;
//   simulated  standsim started as a child process, talked to over the same
//              protocols (loopback Modbus TCP or RTU on a pty, the block on a pty);
//   fake       the same simulated stand and block in this process, on a
//              virtual clock: a whole calibration in milliseconds, for tests
//              and for trying a configuration.
// Everything the daemon knows about the simulator lives here and in
// hardware.hpp; the run loop sees only the device interfaces.
#include <string>
#include <vector>

#include "standcal/config/section.hpp"
#include "standcal/sim/options.hpp"

namespace standcal::daemon {

enum class Backend { kReal, kSimulated, kFake };
const char* ToString(Backend backend);  // "real", "simulated", "fake"

struct HardwareOptions {
  Backend backend = Backend::kSimulated;
  std::string standsim_path;   // simulated: default standsim next to the standcal binary
  std::string simulator_yaml;  // the `hardware.simulator` mapping, as YAML text
  sim::SimOptions simulator;   // parsed (validated) simulator options
  // The stand and block are simulated (standsim or in-process): their truth is known.
  bool Simulated() const { return backend != Backend::kReal; }
  static HardwareOptions FromYaml(const config::Section& hardware);
};

// With a simulated backend the `turntable:` and `block:` sections need no
// device (standsim's endpoints are known only once it runs; the fake has
// none): fills what the loaders require, and the block's rate, scale and
// unit from the simulator's, into copies of the two sections.
void FillSimulatedDeviceSections(const HardwareOptions& hardware, YAML::Node& turntable, YAML::Node& block);

// What the run store records as the stand (run.stand for real hardware).
std::string StandName(const HardwareOptions& hardware, const std::string& configured_stand);

}  // namespace standcal::daemon
