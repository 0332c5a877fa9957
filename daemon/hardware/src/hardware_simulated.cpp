// hardware.backend: simulated — everything the daemon knows about running
// standsim: its configuration file in the run directory, the launcher
// (sim::StandsimProcess, --truth-out, --die-with-parent), its endpoints
// replacing the placeholder devices, and its time_scale as the TimeBase.
#include <algorithm>
#include <filesystem>
#include <vector>

#include "hardware_backends.hpp"
#include "standcal/common/atomic_file.hpp"
#include "standcal/drivers/factory.hpp"
#include "standcal/sim/exact_model.hpp"
#include "standcal/sim/standsim_process.hpp"

namespace standcal::hardware {

namespace fs = std::filesystem;

Status WriteSimulatorFiles(const settings::DaemonConfig& config, const std::string& run_dir, bool with_truth) {
  if (auto s = WriteFileAtomically(fs::path(run_dir) / "simulator.yaml", config.hardware.simulator_yaml); !s.ok())
    return s;
  if (!with_truth) return OkStatus();
  // The same file standsim writes (--truth-out): the first block's truth at
  // the top level, every block's under `blocks:`.
  return WriteFileAtomically(fs::path(run_dir) / "truth.yaml", sim::TruthFileYaml(config.hardware.simulator));
}

Result<run::Hardware> MakeSimulatedHardware(const settings::DaemonConfig& config, const std::string& run_dir) {
  if (auto s = WriteSimulatorFiles(config, run_dir, false); !s.ok()) return s.error();
  const std::string program =
      config.hardware.standsim_path.empty() ? sim::DefaultStandsimPath() : config.hardware.standsim_path;
  auto process = std::make_shared<sim::StandsimProcess>();
  const fs::path dir = run_dir;
  if (auto s = process->Start(program, {"--config", (dir / "simulator.yaml").string(), "--truth-out",
                                        (dir / "truth.yaml").string(), "--die-with-parent"});
      !s.ok())
    return s.error();
  const sim::Endpoints& e = process->endpoints();
  drivers::TurntableOptions tt = config.turntable;
  std::string turntable_at = e.ModbusText();
  switch (tt.protocol) {
    case drivers::TurntableProtocol::kModbus:
      if (e.transport == sim::Transport::kTcp) {
        tt.transport = drivers::ModbusTransport::kTcp;
        tt.tcp.host = e.host;
        tt.tcp.port = e.tcp_port;
      } else {
        tt.transport = drivers::ModbusTransport::kRtu;
        tt.rtu.device = e.rtu_path;
        tt.rtu.rs485 = false;  // a pty cannot do RS-485 mode
      }
      break;
    case drivers::TurntableProtocol::kCommand:
      // ServeConfiguredDevices gave the simulator the same command set.
      if (!e.HasCommand())
        return MakeError(Error::Code::kInternal, program +
                                                     " printed no command-set endpoint (command-tcp or "
                                                     "command-serial) although the turntable speaks a command set");
      if (e.command_tcp_port > 0) {
        tt.command.transport = drivers::CommandOptions::Transport::kTcp;
        tt.command.host = e.command_host;
        tt.command.port = e.command_tcp_port;
      } else {
        tt.command.transport = drivers::CommandOptions::Transport::kSerial;
        tt.command.serial.device = e.command_path;
        tt.command.serial_transport = drivers::TransportKind::kTermios;  // libserialport cannot open ptys
      }
      turntable_at = e.CommandText();
      break;
  }
  // One pty per simulated block, in the order of blocks: ([0] is block-serial).
  const std::vector<std::string> paths = e.BlockPaths();
  const size_t blocks = std::max<size_t>(1, config.blocks.size());
  if (paths.size() < blocks)
    return MakeError(Error::Code::kInternal, program + " printed " + std::to_string(paths.size()) +
                                                 " block endpoint(s) (block-serial, block-serial-I) for " +
                                                 std::to_string(blocks) + " configured blocks");
  const auto block_at = [&](const drivers::BlockOptions& configured, const std::string& path) {
    drivers::BlockOptions bl = configured;
    bl.serial.device = path;
    bl.transport = drivers::TransportKind::kTermios;  // libserialport cannot open ptys
    // Samples arrive time_scale times faster than the nominal rate: what a
    // format without a counter judges gaps against (ArrivalGapDetector).
    bl.time_scale = config.hardware.simulator.time_scale;
    return drivers::MakeBlock(bl);
  };
  run::Hardware h;
  h.keep_alive = process;
  h.clock = std::make_shared<SteadyWallClock>();
  h.time = TimeBase(config.hardware.simulator.time_scale);
  h.turntable = drivers::MakeTurntable(tt);
  h.block = block_at(config.block, paths[0]);
  std::string block_paths = paths[0];
  for (size_t i = 1; i < config.blocks.size(); ++i) {
    h.more_blocks.push_back(block_at(config.blocks[i].device, paths[i]));
    block_paths += ", " + paths[i];
  }
  h.block_names = BlockNames(config);
  h.description = "simulator pid " + std::to_string(process->pid()) + ": " + turntable_at +
                  (config.blocks.size() > 1 ? ", blocks " : ", block ") + block_paths + ", time scale " +
                  std::to_string(h.time.stand_per_wall());
  return h;
}

}  // namespace standcal::hardware
