#pragma once
// The control socket's queue requests (submit, queue, cancel, queue_pause,
// queue_resume; docs/daemon.md §3), answered from the daemon's run queue;
// and the run commands (pause, resume, abort, report) refused while no item
// is running, so an operator is told rather than a command left for a later
// run. Status and the run commands during a run go on to the run as before.
// Runs on the control server's thread.
#include <functional>
#include <string>
#include <vector>

#include "standcal/control/control_socket.hpp"
#include "standcal/service/locked_run_queue.hpp"

namespace standcal::service {

// Checks a submitted configuration: "" when it loads, else the message
// (file, key, what is allowed). Default: LoadDaemonConfig.
using ConfigValidator = std::function<std::string(const std::string& path)>;
std::string ValidateByLoading(const std::string& path);

class QueueRequestHandler : public control::ControlRequestHandler {
 public:
  // `run_commands`: the queue the running item's run drains (cancel of the
  // running item pushes an abort there).
  QueueRequestHandler(LockedRunQueue& queue, control::CommandQueue& run_commands,
                      ConfigValidator validate = ValidateByLoading);
  std::optional<std::string> Handle(const control::ControlRequest& request,
                                    const control::PeerCredentials& peer) override;

 private:
  std::string Submit(const control::ControlRequest& request);
  std::string List();
  std::string Cancel(const control::ControlRequest& request, const control::PeerCredentials& peer);
  std::string SetPaused(bool paused, const std::string& reason);
  LockedRunQueue& queue_;
  control::CommandQueue& run_commands_;
  ConfigValidator validate_;
};

// The `queue` reply lists at most this many pending items (the earliest) and
// finished items (the latest); the counts left out are in the reply.
inline constexpr int kQueueListMaxPending = 80;
inline constexpr int kQueueListMaxFinished = 40;

// The `queue` reply, flat JSON: "paused", "pause_reason", "pending",
// "items" (n), then per listed item k = 1..n "item<k>_id", "_state",
// "_config", "_repeat_index", "_repeat_total", "_run_id", "_submitted_utc",
// "_started_utc", "_ended_utc", "_reason"; "pending_omitted",
// "finished_omitted". ParseQueueReply reads it back (the CLI).
std::string FormatQueueReply(const std::vector<store::QueueItem>& items, const store::QueueFlags& flags);
struct QueueListing {
  store::QueueFlags flags;
  int pending = 0;
  int pending_omitted = 0, finished_omitted = 0;
  std::vector<store::QueueItem> items;
};
Result<QueueListing> ParseQueueReply(const control::FlatJsonObject& reply);

}  // namespace standcal::service
