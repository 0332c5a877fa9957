#pragma once
// A calibration run: plan → for each position move, settle, acquire, check,
// store → estimates at the reached angles → report. `standcal run` runs it in
// the foreground; `standcal daemon` runs it as the systemd service.
#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "standcal/daemon/control_socket.hpp"
#include "standcal/daemon/notifier.hpp"
#include "standcal/daemon/position_checks.hpp"
#include "standcal/daemon/run_store.hpp"
#include "standcal/drivers/modbus_turntable.hpp"
#include "standcal/drivers/serial_block.hpp"
#include "standcal/estimator/estimates.hpp"
#include "standcal/estimator/plan.hpp"
#include "standcal/sim/options.hpp"

namespace standcal::daemon {

// `run:` — how each position is measured. Times are stand seconds (with a
// simulated stand, the simulator's time: wall time × time_scale).
struct RunOptions {
  double settle_time_s = 2.0;        // encoders inside the deadband this long before acquiring
  double settle_timeout_s = 60.0;    // give up settling after this
  double dwell_s = 10.0;             // acquisition per position (samples = dwell × sample rate)
  double angle_read_interval_s = 0.2;  // encoder reads during the dwell
  int max_attempts = 3;              // measurements of one position before it is reported failed
  int max_consecutive_failed = 5;    // this many failed positions in a row stop the run (0 = never)
  bool remeasure_failed_at_end = false;  // positions failing max_attempts get max_attempts more at the end
  // After estimation, a residual larger than sigma allows (the consistency
  // check) has its position measured again and the estimates recomputed, up
  // to this many times; then the run fails as inconsistent. 0 = fail at once.
  int consistency_remeasure = 5;
  double io_recovery_s = 30;         // wall s: keep retrying a lost Modbus link / block port this long
  // Block settle (after the encoders settled, before the dwell; stand seconds,
  // timed by the block's sample counter). A block whose warm-up transient is
  // re-triggered by every move needs it: what is left of the transient when
  // the dwell starts is nearly the same offset at every position and passes
  // the per-position checks (docs/reliability.md, finding 11). 0 = off.
  double block_settle_min_s = 0;     // samples read and discarded first (set to several warm-up τ)
  double block_settle_window_s = 0;  // then windows of this length until two consecutive means agree
  // ... to within this many sigma·g_model, for every accelerometer.
  double block_settle_max_change_sigma = 0.25;
  double block_settle_timeout_s = 300;  // not settled after this long: the attempt fails
  double g_model = 9.80665;          // ĝ in the block's unit (1 for g, counts per g for counts)
  std::string order = "nearest";     // nearest (short stand travel) | plan
  std::string plan_file;             // a precomputed plan.yaml; empty: compute
  std::string block_serial = "unknown";
  std::string stand = "unknown";
  std::string Validate() const;
  static RunOptions FromYaml(const config::Section& run);
};

// `hardware:` — real devices, or the built-in simulator started as a child
// process and talked to over the same protocols (loopback Modbus TCP or RTU on
// a pty, the block on a pty).
struct HardwareOptions {
  std::string backend = "simulated";  // simulated | real
  std::string standsim_path;          // default: standsim next to the standcal binary
  std::string simulator_yaml;         // the `hardware.simulator` mapping, as YAML text
  sim::SimOptions simulator;          // parsed (validated) simulator options
  static HardwareOptions FromYaml(const config::Section& hardware);
};

// Everything a run needs, parsed and validated once at start-up.
struct DaemonConfig {
  std::string file;
  std::string text;  // the file's bytes (stored with the run, hashed)
  estimator::PlanOptions plan;
  estimator::CoarseOptions coarse;
  RunOptions run;
  HardwareOptions hardware;
  drivers::TurntableOptions turntable;
  drivers::BlockOptions block;
  CheckOptions checks;
  RunStoreOptions store;
  ControlSocketOptions control;
  bool control_configured = false;  // `control.socket_path` given explicitly
};
// Throws config::ConfigError naming file, key and what is allowed.
DaemonConfig LoadDaemonConfig(const std::string& file);
// The same from text (e.g. the configuration stored with a run); `file` names it in messages.
DaemonConfig ParseDaemonConfig(const std::string& text, const std::string& file);

struct RunSummary {
  bool completed = false;  // every position measured and estimates computed
  RunState state = RunState::kFailed;
  std::string run_id;
  std::string run_dir;
  std::string message;
  int positions_total = 0;
  int positions_measured_now = 0;  // in this process (a resumed run measured fewer)
  int positions_resumed = 0;       // already stored when this process started
  int remeasured = 0;
  int failed_positions = 0;
  double wall_seconds = 0;
  std::string BriefReport() const;
};

struct RunContext {
  std::string data_dir;                    // runs live in data_dir/<run-id>/
  bool foreground = true;                  // print progress on stdout
  std::atomic<bool>* stop_requested = nullptr;  // SIGTERM/SIGINT: stop safely, keep the run resumable
  Notifier* notifier = nullptr;
};

// Never throws: every failure is in the summary, the axes are stopped first.
RunSummary ExecuteRun(const DaemonConfig& config, const RunContext& context);

// Report from a run directory's store (used by `standcal report` and at the end of a run).
struct ReportOutcome {
  bool ok = false;  // estimates computed (trustworthy only if `estimation.Trustworthy()`)
  std::string message;
  std::string report_dir;
  std::vector<estimator::ParameterEstimate> estimates;
  std::vector<std::pair<std::string, double>> truth;  // when simulated
  bool coarse_applied = false;
  estimator::EstimationResult estimation;  // everything the estimator found (consistency, residuals, …)
};
ReportOutcome BuildReport(const DaemonConfig& config, RunStore& store, const estimator::Plan& plan);

}  // namespace standcal::daemon
