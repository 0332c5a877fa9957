#pragma once
// The options of each `standcal` command, as the command line gave them
// (command_line.cpp defines and parses them; the commands check what
// depends on more than one option and say why in their own words).
#include <string>
#include <vector>

namespace standcal::cli {

// `standcal run`, `daemon`, `status | pause | resume | abort` and `report`
// (docs/daemon.md).
struct CommandArgs {
  std::string config, data_dir, socket, reason;
  std::string run;  // report's RUN-DIR | RUN-ID
  bool json = false;
  bool once = false;  // daemon --once
};

// `standcal submit`, `queue [pause | resume]` and `cancel` (docs/daemon.md §7).
struct QueueArgs {
  std::string socket, data_dir, config, reason;
  std::string repeat = "1";  // submit --repeat, checked by the command (1..kMaxSubmitRepeat)
  bool json = false;
  std::vector<std::string> positional;  // cancel's ID; anything else is refused by its command
};

// `standcal plan --config FILE --out DIR [--solver fast|clp|ipopt] [--union] [--data-dir DIR]`.
struct PlanArgs {
  std::string config, out_dir, solver, data_dir;
  bool union_plan = false;
};

// `standcal apply --calibration FILE [--in CSV] [--out CSV]`.
struct ApplyArgs {
  std::string calibration, in, out;
};

// `standcal history --data-dir DIR --block SERIAL [--json] [--svg FILE]`.
struct HistoryArgs {
  std::string data_dir, block, svg;
  bool json = false;
};

}  // namespace standcal::cli
