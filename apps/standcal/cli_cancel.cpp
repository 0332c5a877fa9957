// `standcal cancel ID`: cancel a pending item, or abort the running one
// (reason "cancelled"; docs/daemon.md §7).
#include <cstdio>
#include <cstdlib>

#include "cli.hpp"
#include "command_line.hpp"
#include "queue_client.hpp"
#include "standcal/run/exit_codes.hpp"

namespace standcal::cli {

int CancelCommand(const QueueArgs& a) {
  char* end = nullptr;
  const long long id = a.positional.size() == 1 ? std::strtoll(a.positional[0].c_str(), &end, 10) : 0;
  if (a.positional.size() != 1 || end == nullptr || *end != '\0' || id < 1)
    return UsageError("cancel", a.positional.empty() ? "the item's ID is required (`standcal queue` lists them)"
                                                     : "ID must be one integer >= 1 (`standcal queue` lists them)");
  int code = run::kExitOk;
  auto reply =
      Ask("cancel", a, control::FlatJsonWriter().Add("cmd", "cancel").Add("id", static_cast<int64_t>(id)).str(), code);
  if (!reply) return code;
  const control::JsonValue* now = reply->Find("now");
  const bool aborting = now && now->type == control::JsonValue::Type::kString && now->string == "aborting";
  std::printf("cancel: item %lld %s\n", id, aborting ? "is running: its run is being aborted" : "cancelled");
  return run::kExitOk;
}

}  // namespace standcal::cli
