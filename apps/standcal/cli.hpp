#pragma once
// The commands of the `standcal` program, one file each (cli_<command>.cpp;
// command_line.cpp defines their options, main.cpp dispatches). Each returns
// the process exit code (standcal/run/exit_codes.hpp): 0 success, 1 the work
// failed, 2 bad command line or configuration.
#include <string>
#include <vector>

#include "command_args.hpp"
#include "standcal/run/exit_codes.hpp"

namespace standcal::cli {

int PlanCommand(const PlanArgs& args);
int RunCommand(const CommandArgs& args);
int DaemonCommand(const CommandArgs& args);
// status | pause | resume | abort, over the control socket.
int ControlSocketCommand(const std::string& command, const CommandArgs& args);
// submit | queue | cancel: the daemon's run queue, over the control socket.
int SubmitCommand(const QueueArgs& args);
// `verb`: "" (list the queue), "pause" or "resume".
int QueueCommand(const std::string& verb, const QueueArgs& args);
int CancelCommand(const QueueArgs& args);
int ReportCommand(const CommandArgs& args);
// apply --calibration FILE [--in CSV] [--out CSV]: compensate raw readings.
int ApplyCommand(const ApplyArgs& args);
// calibration RUN-DIR: write calibration.yaml again from the store, register the run.
int CalibrationCommand(const std::vector<std::string>& run_dirs);
// history --data-dir DIR --block SERIAL [--json] [--svg FILE].
int HistoryCommand(const HistoryArgs& args);

}  // namespace standcal::cli
