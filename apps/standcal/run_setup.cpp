#include "run_setup.hpp"

#include <fmt/format.h>

#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <filesystem>

#include "command_line.hpp"
#include "standcal/hardware/hardware.hpp"
#include "standcal/run/exit_codes.hpp"

namespace standcal::cli {

namespace {

namespace fs = std::filesystem;
std::atomic<bool> g_stop_requested{false};

void OnSignal(int) { g_stop_requested.store(true); }

}  // namespace

std::atomic<bool>& StopRequested() { return g_stop_requested; }

int ExitCodeOf(const Error& error) {
  return error.code == Error::Code::kInvalidArgument ? run::kExitUsage : run::kExitFailed;
}

Result<RunSetup> PrepareRun(const std::string& name, const CommandArgs& a, bool daemon_mode) {
  if (a.config.empty() || (!daemon_mode && a.data_dir.empty()))
    return MakeError(
        Error::Code::kInvalidArgument,
        std::string(daemon_mode ? "--config FILE is required" : "--config FILE and --data-dir DIR are required") +
            "\nusage: " + SynopsisOf(name));
  RunSetup setup;
  setup.once = a.once;
  try {
    setup.config = settings::LoadDaemonConfig(a.config);
    // --socket: the control socket of this instance (standcal@.service gives
    // each bench its own), over control.socket_path.
    if (!a.socket.empty()) {
      setup.config.control.socket_path = a.socket;
      setup.config.control_configured = true;
      if (Status s = setup.config.control.Validate(); !s)
        throw config::ConfigError("(command line)", "--socket", s.error().message);
    }
  } catch (const config::ConfigError& e) {
    return MakeError(Error::Code::kInvalidArgument, std::string("configuration error: ") + e.what());
  }
  // The run measures one block in this version (docs/configuration.md,
  // "Several blocks"): said before the data directory is touched. A queued
  // run of such a file is refused by the run itself.
  if (!daemon_mode && setup.config.blocks.size() > 1)
    return MakeError(Error::Code::kInvalidArgument,
                     fmt::format("{}: blocks: {} blocks are configured: this version's `standcal run` measures one "
                                 "block; `standcal plan --config {} --out DIR` computes their shared plan "
                                 "(docs/configuration.md, \"Several blocks\")",
                                 a.config, setup.config.blocks.size(), a.config));
  spdlog::set_default_logger(spdlog::stderr_color_mt("standcal"));
  spdlog::set_pattern(daemon_mode ? "%l: %v" : "%H:%M:%S %l: %v");  // the journal adds its own time stamps
  if (!daemon_mode) spdlog::set_level(spdlog::level::warn);
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);

  setup.data_dir = a.data_dir.empty() ? setup.config.store.data_dir : a.data_dir;
  std::error_code ec;
  fs::create_directories(setup.data_dir, ec);
  if (ec)
    return MakeError(Error::Code::kIo, "cannot create the data directory " + setup.data_dir + ": " + ec.message());
  // One process per data directory and stand, for the process's life: a
  // second run or daemon here is refused before it reads or writes anything,
  // naming the holder.
  auto lock = FileLock::Take((fs::path(setup.data_dir) / "standcal.lock").string(), "data directory " + setup.data_dir,
                             hardware::DescribeStand(setup.config));
  if (lock.ok())
    setup.lock = std::move(lock).value();
  else if (lock.error().code == Error::Code::kBusy)
    return lock.error();
  else  // A directory nothing can be written in: the run's own checks say so, with the run's reason.
    spdlog::warn("data directory {}: no lock ({}); the run goes on unguarded", setup.data_dir, lock.error().message);
  return setup;
}

}  // namespace standcal::cli
