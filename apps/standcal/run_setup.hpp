#pragma once
// What `standcal run` and `standcal daemon` do before either starts: the
// command line, the configuration (--socket over control.socket_path),
// logging, the stop signals (SIGTERM, SIGINT) and the data directory.
#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "command_args.hpp"
#include "standcal/common/file_lock.hpp"
#include "standcal/common/result.hpp"
#include "standcal/control/notifier.hpp"
#include "standcal/settings/daemon_config.hpp"

namespace standcal::cli {

struct RunSetup {
  settings::DaemonConfig config;
  std::string data_dir;  // --data-dir, else store.data_dir; created
  bool once = false;     // daemon --once
  // DIR/standcal.lock, held while this lives (docs/daemon.md §2, "One process
  // per data directory and stand").
  std::optional<FileLock> lock;
};

// `name`: "run" or "daemon". An error's message is what to print after
// "standcal NAME: " (a bad command line: its usage follows); kInvalidArgument is a bad command line or
// configuration (exit 2), anything else a failure (exit 1): ExitCodeOf — a
// data directory another process holds (kBusy) among them, refused before
// anything in it is read or written.
Result<RunSetup> PrepareRun(const std::string& name, const CommandArgs& args, bool daemon_mode);
int ExitCodeOf(const Error& error);

// Set by SIGTERM and SIGINT once PrepareRun has installed the handlers: stop
// safely, keep the run resumable.
std::atomic<bool>& StopRequested();

}  // namespace standcal::cli
