#pragma once
// The hardware factory: the one place that turns `hardware.backend` into
// devices (docs/daemon.md §6, "Hardware"). The run loop gets a Hardware and
// sees only drivers::Turntable, drivers::AccelerometerBlock, a WallClock and
// the TimeBase relating stand seconds to wall seconds.
//
//   real       drivers::MakeTurntable / MakeBlock for the `turntable:` and
//              `block:` sections (with `blocks:` one MakeBlock per entry,
//              run::Hardware::more_blocks); the steady clock; stand time =
//              wall time.
//   simulated  standsim started as a child (hardware_simulated.cpp: its
//              configuration and truth files in the run directory, its
//              endpoints, its time_scale), and the same real drivers
//              connected to it.
//   fake       the in-process stand and block (sim/in_process_devices.hpp)
//              on a virtual clock (hardware_fake.cpp).
// Both simulated backends have one simulated block per `blocks:` entry
// (docs/configuration.md, "Several blocks"), each on its own line.
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "standcal/common/clock.hpp"
#include "standcal/common/result.hpp"
#include "standcal/common/virtual_clock.hpp"
#include "standcal/drivers/accelerometer_block.hpp"
#include "standcal/drivers/turntable.hpp"
#include "standcal/run/devices.hpp"
#include "standcal/settings/daemon_config.hpp"

namespace standcal::sim {
class InProcessRig;
}

namespace standcal::hardware {

// What the configured backend drives, in one line for the data directory's
// lock (docs/daemon.md §9, "One process per stand"): "stand: modbus-tcp
// 10.0.0.7:502, block /dev/ttyUSB0", "stand: simulated (standsim)"; with
// several blocks every block's port ("…, blocks /dev/ttyUSB0, /dev/ttyUSB1"). A TCP
// stand cannot be locked itself; a process refused by the lock reads it here.
std::string DescribeStand(const settings::DaemonConfig& config);

// Builds the configured backend's devices (not yet connected). `run_dir`
// holds what a simulated backend writes (simulator.yaml, truth.yaml).
Result<run::Hardware> MakeHardware(const settings::DaemonConfig& config, const std::string& run_dir);

// The fake backend's parts, for tests that script faults or operator
// commands on its clock, or reach into the simulated stand.
struct FakeHardware {
  std::shared_ptr<VirtualWallClock> clock;
  std::shared_ptr<sim::InProcessRig> rig;
};
// The fake backend on `clock` (a fresh one when null); `parts`, when given,
// receives the clock and the rig.
Result<run::Hardware> MakeFakeHardware(const settings::DaemonConfig& config, const std::string& run_dir,
                                       std::shared_ptr<VirtualWallClock> clock = nullptr,
                                       FakeHardware* parts = nullptr);

}  // namespace standcal::hardware
