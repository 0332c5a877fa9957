// `standcal daemon --config FILE [--data-dir DIR] [--socket PATH] [--once]`:
// the systemd service. It stays up between runs, working through its queue
// (standcal/service/queue_daemon.hpp); --once: until nothing is pending.
#include <cstdio>

#include "cli.hpp"
#include "run_setup.hpp"
#include "standcal/service/queue_daemon.hpp"

namespace standcal::cli {

int DaemonCommand(const CommandArgs& args) {
  auto setup = PrepareRun("daemon", args, true);
  if (!setup.ok()) {
    std::fprintf(stderr, "standcal daemon: %s\n", setup.error().message.c_str());
    return ExitCodeOf(setup.error());
  }
  control::Notifier notifier = control::Notifier::FromEnvironment();
  service::QueueDaemonContext q;
  q.data_dir = setup->data_dir;
  q.once = setup->once;
  q.stop_requested = &StopRequested();
  q.notifier = &notifier;
  return service::RunQueueDaemon(setup->config, q);
}

}  // namespace standcal::cli
