#pragma once
// The options shared by `standcal run`, `daemon`, `status | pause | resume |
// abort` and `report` (docs/daemon.md), parsed the same way for each.
#include <string>
#include <vector>

namespace standcal::cli {

struct CommandArgs {
  std::string config, data_dir, socket, reason;
  std::string run;  // the positional argument (report's RUN-DIR | RUN-ID)
  bool json = false;
  bool once = false;  // daemon --once
  std::string error;  // why the command line is not valid ("" when it is)
};

// `allow_positional`: one argument without a leading '-' is taken as `run`.
CommandArgs ParseCommandArgs(const std::vector<std::string>& args, bool allow_positional);

}  // namespace standcal::cli
