#include "command_args.hpp"

namespace standcal::cli {

CommandArgs ParseCommandArgs(const std::vector<std::string>& args, bool allow_positional) {
  CommandArgs a;
  for (size_t i = 0; i < args.size(); ++i) {
    auto value = [&](std::string& into) {
      if (i + 1 >= args.size())
        a.error = args[i] + " needs a value";
      else
        into = args[++i];
    };
    if (args[i] == "--config")
      value(a.config);
    else if (args[i] == "--data-dir")
      value(a.data_dir);
    else if (args[i] == "--socket")
      value(a.socket);
    else if (args[i] == "--reason")
      value(a.reason);
    else if (args[i] == "--json")
      a.json = true;
    else if (args[i] == "--once")
      a.once = true;
    else if (allow_positional && a.run.empty() && args[i][0] != '-')
      a.run = args[i];
    else
      a.error = "unknown argument '" + args[i] + "'";
  }
  return a;
}

}  // namespace standcal::cli
