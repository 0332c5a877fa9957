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

namespace standcal::settings {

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
// `file` is the configuration file (for messages). With turntable.protocol
// command the placeholders are the command set's link
// (turntable.command.transport / tcp / serial). `block_index`: which of the
// fixture's blocks `block` is (`blocks:` order); its rate and scale are the
// simulator's block of that index (hardware.simulator.blocks[i], or the one
// hardware.simulator.block for the first).
void FillSimulatedDeviceSections(const HardwareOptions& hardware, const std::string& file, YAML::Node& turntable,
                                 YAML::Node& block, size_t block_index = 0);

// With a simulated backend the simulator speaks what the devices are
// configured to speak: the turntable's command set (turntable.protocol:
// command, turntable.command.description and .address) becomes the
// simulator's `command:` section, the block's stream description
// (block.format) its block.format — unless hardware.simulator sets them
// itself (an emulator deliberately unlike the configured description). A
// relative description path is made absolute (from the configuration file's
// folder): the simulator reads its copy of the options from the run
// directory. `hardware.simulator` is parsed again with them.
// With several blocks (`blocks:`) and hardware.simulator.blocks, simulated
// block i serves blocks[i]'s format; with the single hardware.simulator.block
// only the first block's is served.
void ServeConfiguredDevices(HardwareOptions& hardware, const config::Section& turntable, const config::Section& block);
void ServeConfiguredDevices(HardwareOptions& hardware, const config::Section& turntable,
                            const std::vector<config::Section>& blocks);

// What the run store records as the stand (run.stand for real hardware).
std::string StandName(const HardwareOptions& hardware, const std::string& configured_stand);

}  // namespace standcal::settings
