// `standcal queue [--json] | queue pause [--reason TEXT] | queue resume`:
// the daemon's queue: pending, running, finished with end state, run id,
// reason (docs/daemon.md §7).
#include <cstdio>

#include "cli.hpp"
#include "queue_client.hpp"
#include "standcal/run/exit_codes.hpp"
#include "standcal/service/queue_requests.hpp"

namespace standcal::cli {

namespace {

void PrintListing(const service::QueueListing& l) {
  int running = 0;
  for (const store::QueueItem& q : l.items) running += q.state == store::QueueItemState::kRunning;
  std::printf("queue: %d running, %d pending%s%s\n", running, l.pending, l.flags.paused ? "; paused: " : "",
              l.flags.paused ? l.flags.pause_reason.c_str() : "");
  if (l.finished_omitted > 0) std::printf("(%d older finished items not shown)\n", l.finished_omitted);
  if (l.items.empty()) return;
  std::printf("%5s  %-9s  %-7s  %-22s  %-24s  %s\n", "ID", "STATE", "REPEAT", "RUN", "ENDED", "CONFIG");
  for (const store::QueueItem& q : l.items) {
    const std::string repeat = std::to_string(q.repeat_index) + "/" + std::to_string(q.repeat_total);
    std::printf("%5lld  %-9s  %-7s  %-22s  %-24s  %s\n", static_cast<long long>(q.id), ToString(q.state),
                repeat.c_str(), q.run_id.empty() ? "-" : q.run_id.c_str(),
                q.ended_utc.empty() ? "-" : q.ended_utc.c_str(), q.config_path.c_str());
    if (!q.reason.empty()) std::printf("%5s  reason: %s\n", "", q.reason.c_str());
  }
  if (l.pending_omitted > 0) std::printf("(%d more pending items not shown)\n", l.pending_omitted);
}

}  // namespace

int QueueCommand(const std::string& verb, const QueueArgs& a) {
  int code = run::kExitOk;
  if (!verb.empty()) {
    control::FlatJsonWriter w;
    w.Add("cmd", verb == "pause" ? "queue_pause" : "queue_resume");
    if (!a.reason.empty()) w.Add("reason", a.reason);
    auto reply = Ask("queue " + verb, a, w.str(), code);
    if (!reply) return code;
    std::printf("queue %s: %s\n", verb.c_str(),
                verb == "pause" ? "paused (the running item finishes; no new one starts)" : "resumed");
    return run::kExitOk;
  }
  std::string raw;
  auto reply = Ask("queue", a, control::FlatJsonWriter().Add("cmd", "queue").str(), code, &raw);
  if (!reply) return code;
  if (a.json) {
    std::printf("%s\n", raw.c_str());
    return run::kExitOk;
  }
  auto listing = service::ParseQueueReply(*reply);
  if (!listing.ok()) {
    std::fprintf(stderr, "standcal queue: %s\n", listing.error().message.c_str());
    return run::kExitFailed;
  }
  PrintListing(listing.value());
  return run::kExitOk;
}

}  // namespace standcal::cli
