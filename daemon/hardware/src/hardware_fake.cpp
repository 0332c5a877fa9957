// hardware.backend: fake — the simulated stand and block in this process
// (sim::InProcessRig: the same physics, exact model and fault knobs as
// standsim) on a virtual clock. The block's frames go through the real
// block driver over an in-process line; the turntable has the controller
// semantics of docs/protocols.md. Stand time = virtual wall time (the
// simulator's time_scale does not apply: nothing waits for real).
#include "hardware_backends.hpp"
#include "standcal/drivers/factory.hpp"
#include "standcal/sim/in_process_devices.hpp"

namespace standcal::hardware {

Result<run::Hardware> MakeFakeHardware(const settings::DaemonConfig& config, const std::string& run_dir,
                                       std::shared_ptr<VirtualWallClock> clock, FakeHardware* parts) {
  if (auto s = WriteSimulatorFiles(config, run_dir, true); !s.ok()) return s.error();
  if (!clock) clock = std::make_shared<VirtualWallClock>();
  auto rig = std::make_shared<sim::InProcessRig>(config.hardware.simulator, clock, 1.0);
  run::Hardware h;
  h.clock = clock;
  h.time = TimeBase(1.0);
  h.turntable = std::make_unique<sim::InProcessTurntable>(rig, config.turntable);
  h.block = drivers::MakeBlock(config.block, std::make_unique<sim::InProcessSerialLine>(rig));
  // The fixture's other blocks, each on its own line of the rig (the
  // configuration has one simulated block per `blocks:` entry).
  for (size_t i = 1; i < config.blocks.size() && i < rig->BlockCount(); ++i)
    h.more_blocks.push_back(
        drivers::MakeBlock(config.blocks[i].device, std::make_unique<sim::InProcessSerialLine>(rig, i)));
  h.block_names = BlockNames(config);
  h.description =
      "in-process fake stand and block (virtual clock, seed " + std::to_string(config.hardware.simulator.seed) + ")";
  if (parts) *parts = {clock, rig};
  return h;
}

}  // namespace standcal::hardware
