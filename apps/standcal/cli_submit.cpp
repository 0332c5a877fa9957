// `standcal submit --config FILE [--repeat N]`: queue N runs of FILE in the
// daemon (docs/daemon.md §7).
#include <cstdio>
#include <filesystem>

#include "cli.hpp"
#include "queue_client.hpp"
#include "standcal/run/exit_codes.hpp"

namespace standcal::cli {

namespace fs = std::filesystem;

int SubmitCommand(const std::vector<std::string>& args) {
  const std::string usage = "submit --config FILE [--repeat N] " + std::string(kSocketUsage);
  QueueArgs a = ParseQueueArgs(args);
  if (a.error.empty() && a.config.empty()) a.error = "--config FILE is required";
  if (a.error.empty() && !a.positional.empty()) a.error = "unexpected argument '" + a.positional[0] + "'";
  if (!a.error.empty()) return Usage("submit", a.error, usage);
  std::error_code ec;
  // The daemon reads the file when the item's turn comes, from its own
  // working directory: the path it gets is absolute.
  const std::string config = fs::absolute(a.config, ec).lexically_normal().string();
  if (ec || !fs::is_regular_file(config, ec)) return Usage("submit", "--config " + a.config + ": no such file", usage);
  int code = run::kExitOk;
  auto reply =
      Ask("submit", a,
          control::FlatJsonWriter().Add("cmd", "submit").Add("config", config).Add("repeat", a.repeat).str(), code);
  if (!reply) return code;
  const int first = static_cast<int>(NumberIn(*reply, "first_id"));
  const int last = static_cast<int>(NumberIn(*reply, "last_id"));
  if (first == last)
    std::printf("submitted: item %d (%s)\n", first, config.c_str());
  else
    std::printf("submitted: items %d to %d (%s, %d runs)\n", first, last, config.c_str(), a.repeat);
  return run::kExitOk;
}

}  // namespace standcal::cli
