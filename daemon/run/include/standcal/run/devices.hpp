#pragma once
// The devices a run is given (RunContext::make_hardware): the run sees only
// the device interfaces, its wall clock and the time base relating stand
// seconds to wall seconds. Which devices they are (real, standsim, the
// in-process fake) is decided by the hardware part (standcal/hardware/),
// which the run does not depend on.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "standcal/common/clock.hpp"
#include "standcal/common/result.hpp"
#include "standcal/drivers/accelerometer_block.hpp"
#include "standcal/drivers/turntable.hpp"
#include "standcal/settings/daemon_config.hpp"

namespace standcal::run {

struct Hardware {
  // Whatever must outlive the devices (the standsim child); declared first,
  // so it is released last.
  std::shared_ptr<void> keep_alive;
  std::shared_ptr<WallClock> clock;
  TimeBase time;  // stand seconds per wall second
  std::unique_ptr<drivers::Turntable> turntable;
  // The first block of the fixture (config.blocks[0]): the one the run
  // measures.
  std::unique_ptr<drivers::AccelerometerBlock> block;
  // The fixture's other blocks, config.blocks[1..N-1] in `blocks:` order
  // (docs/configuration.md, "Several blocks"); empty with one block. Opened
  // by ConnectHardware with the first; this version's run refuses several
  // blocks before it builds its hardware, so nothing else reads them yet.
  std::vector<std::unique_ptr<drivers::AccelerometerBlock>> more_blocks;
  // For messages, one per block (block, then more_blocks): where it was
  // configured and its serial, e.g. "blocks[2] (serial A-2)"; may be empty.
  std::vector<std::string> block_names;
  std::string description;  // one line for the run's events: what the devices are
};

// Builds the devices of a run (not yet connected) for `config`; `run_dir`
// holds what a simulated backend writes (simulator.yaml, truth.yaml).
using HardwareMaker = std::function<Result<Hardware>(const settings::DaemonConfig& config, const std::string& run_dir)>;

// Opens the blocks (each port exclusively: the first, then more_blocks),
// then connects the turntable and enables the axes. When a block cannot be
// opened the turntable is not spoken to and is released (hardware.turntable
// is null then); with several blocks the error names the block
// (block_names).
Status ConnectHardware(Hardware& hardware);

}  // namespace standcal::run
