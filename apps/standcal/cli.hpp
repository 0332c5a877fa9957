#pragma once
// The commands of the `standcal` program, one file each (cli_<command>.cpp;
// main.cpp dispatches). Each returns the process exit code
// (standcal/run/exit_codes.hpp): 0 success, 1 the work failed, 2 bad command
// line or configuration.
#include <string>
#include <vector>

#include "standcal/run/exit_codes.hpp"

namespace standcal::cli {

int PlanCommand(const std::vector<std::string>& args);
int RunCommand(const std::vector<std::string>& args);
int DaemonCommand(const std::vector<std::string>& args);
// status | pause | resume | abort, over the control socket.
int ControlSocketCommand(const std::string& command, const std::vector<std::string>& args);
// submit | queue | cancel: the daemon's run queue, over the control socket.
int SubmitCommand(const std::vector<std::string>& args);
int QueueCommand(const std::vector<std::string>& args);
int CancelCommand(const std::vector<std::string>& args);
int ReportCommand(const std::vector<std::string>& args);
// apply --calibration FILE [--in CSV] [--out CSV]: compensate raw readings.
int ApplyCommand(const std::vector<std::string>& args);
// calibration RUN-DIR: write calibration.yaml again from the store, register the run.
int CalibrationCommand(const std::vector<std::string>& args);
// history --data-dir DIR --block SERIAL [--json] [--svg FILE].
int HistoryCommand(const std::vector<std::string>& args);

}  // namespace standcal::cli
