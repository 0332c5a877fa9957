#pragma once
// A calibration run: plan → for each position move, settle, acquire, check,
// store → estimate → report. `standcal run` runs it in the foreground;
// `standcal daemon` runs it as the systemd service. Where each step lives
// (daemon/run/src/): run_plan (plan and the run's store), position_sequencer
// (rounds, attempts, consecutive-failure stop), position_measurer (one
// attempt: move, settle, block_settle, acquire, check_dwell, store_attempt),
// run_conclusion (estimate, consistency re-measure, verification, report), report_now, run_control
// (operator commands, signals), run_stop (ending safely), run_loop (this).
#include <atomic>
#include <functional>
#include <memory>
#include <string>

#include "standcal/control/control_socket.hpp"
#include "standcal/control/notifier.hpp"
#include "standcal/run/devices.hpp"
#include "standcal/run/run_report.hpp"
#include "standcal/settings/daemon_config.hpp"
#include "standcal/store/run_store.hpp"

namespace standcal::run {

struct RunSummary {
  bool completed = false;  // every position measured and estimates computed
  store::RunState state = store::RunState::kFailed;
  // The run stopped for a passing cause (a link or port lost longer than
  // run.io_recovery_s, a signal): it stays unfinished in the store and the
  // next start with the same data directory continues it.
  bool resumable = false;
  std::string run_id;
  std::string run_dir;
  std::string message;
  int positions_total = 0;
  int positions_measured_now = 0;  // in this process (a resumed run measured fewer)
  int positions_resumed = 0;       // already stored when this process started
  int remeasured = 0;
  int failed_positions = 0;
  double wall_seconds = 0;
  std::string BriefReport() const;  // one line, never cut
};

// The steps of a run, as RunContext::on_step sees them start.
enum class RunStep { kPlan, kConnect, kMove, kSettle, kBlockSettle, kAcquire, kCheck, kStore, kEstimate, kReport };
const char* ToString(RunStep step);

struct RunContext {
  std::string data_dir;                         // runs live in data_dir/<run-id>/
  bool foreground = true;                       // print progress on stdout
  std::atomic<bool>* stop_requested = nullptr;  // SIGTERM/SIGINT: stop safely, keep the run resumable
  control::Notifier* notifier = nullptr;
  // For tests and embedding (all optional):
  HardwareMaker make_hardware;  // builds the devices (required: hardware::MakeHardware for the configured backend)
  // Called as each step starts, with the planned position's index (-1 for
  // steps of the whole run): a test can inject operator commands, a crash…
  std::function<void(RunStep step, int position)> on_step;
  // Operator commands in-process; default: the run's own queue, fed by the
  // control socket. The socket (when started) feeds this one too.
  control::CommandQueue* commands = nullptr;
  control::StatusBoard* status = nullptr;  // the published status; default: the run's own
  bool control_socket = true;              // serve the control socket
};

// Never throws: every failure is in the summary, the axes are stopped first.
RunSummary ExecuteRun(const settings::DaemonConfig& config, const RunContext& context);

}  // namespace standcal::run
