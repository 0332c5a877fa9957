#pragma once
// `standcal daemon`: the run queue's loop (docs/daemon.md §7). One control
// server lives across runs (its status board and command queue are handed
// to each run, which then serves no socket of its own); the queue is
// DATA_DIR/queue.sqlite (run_queue.hpp).
//
// On start: an item left running (SIGKILL, a crash, a power cut) runs again
// first — its run continues from the run store as any run does —, then the
// pending items in order. With nothing pending the loop idles: it feeds the
// watchdog, reports "idle, N pending" and wakes at once on a submission.
// SIGTERM stops the run in progress safely and leaves its item running, for
// the next start. A failed run does not stop the queue unless queue.
// stop_on_failure says so (then the queue pauses with the reason); a run
// stopped for a passing cause (a link lost beyond run.io_recovery_s) keeps its
// item running and pauses the queue: `standcal queue resume` continues it.
#include <atomic>
#include <string>

#include "standcal/run/run.hpp"

namespace standcal::service {

struct QueueDaemonContext {
  std::string data_dir;  // DATA_DIR: queue.sqlite and the runs (DATA_DIR/<run-id>/)
  // Process the queue until nothing is pending, then return the last run's
  // exit code (`--once`: the daemon's behaviour before the queue).
  bool once = false;
  std::atomic<bool>* stop_requested = nullptr;  // SIGTERM/SIGINT
  control::Notifier* notifier = nullptr;
  run::HardwareMaker make_hardware;  // tests: the devices of every run; default hardware::MakeHardware
  // Tests: called as each run's step starts.
  std::function<void(run::RunStep step, int position)> on_step;
};

// `daemon_config`: the configuration given with --config (its control
// section is the socket; its queue section the queue's policy; with an empty
// queue and queue.run_at_start, its own run is submitted). Never throws.
// Returns the process exit code (kExitOk, kExitFailed).
int RunQueueDaemon(const settings::DaemonConfig& daemon_config, const QueueDaemonContext& context);

}  // namespace standcal::service
