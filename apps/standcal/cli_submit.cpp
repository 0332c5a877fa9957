// `standcal submit --config FILE [--repeat N]`: queue N runs of FILE in the
// daemon (docs/daemon.md §7).
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "cli.hpp"
#include "command_line.hpp"
#include "queue_client.hpp"
#include "standcal/run/exit_codes.hpp"

namespace standcal::cli {

namespace fs = std::filesystem;

int SubmitCommand(const QueueArgs& a) {
  char* end = nullptr;
  const long repeat = std::strtol(a.repeat.c_str(), &end, 10);
  if (a.repeat.empty() || *end != '\0' || repeat < 1 || repeat > control::kMaxSubmitRepeat)
    return UsageError("submit", "--repeat must be an integer from 1 to " + std::to_string(control::kMaxSubmitRepeat) +
                                    ", not '" + a.repeat + "'");
  if (a.config.empty()) return UsageError("submit", "--config FILE is required");
  std::error_code ec;
  // The daemon reads the file when the item's turn comes, from its own
  // working directory: the path it gets is absolute.
  const std::string config = fs::absolute(a.config, ec).lexically_normal().string();
  if (ec || !fs::is_regular_file(config, ec)) return UsageError("submit", "--config " + a.config + ": no such file");
  int code = run::kExitOk;
  auto reply = Ask("submit", a,
                   control::FlatJsonWriter()
                       .Add("cmd", "submit")
                       .Add("config", config)
                       .Add("repeat", static_cast<int>(repeat))
                       .str(),
                   code);
  if (!reply) return code;
  const int first = static_cast<int>(NumberIn(*reply, "first_id"));
  const int last = static_cast<int>(NumberIn(*reply, "last_id"));
  if (first == last)
    std::printf("submitted: item %d (%s)\n", first, config.c_str());
  else
    std::printf("submitted: items %d to %d (%s, %d runs)\n", first, last, config.c_str(), static_cast<int>(repeat));
  return run::kExitOk;
}

}  // namespace standcal::cli
