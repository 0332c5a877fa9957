#pragma once
// The whole configuration of a run (`standcal run` / `standcal daemon`),
// parsed and validated once at start-up: the only place of the daemon that
// throws (config::ConfigError naming file, key and what is allowed).
#include <optional>
#include <string>
#include <vector>

#include "standcal/drivers/block_options.hpp"
#include "standcal/drivers/turntable_options.hpp"
#include "standcal/estimator/estimates.hpp"
#include "standcal/estimator/motion.hpp"
#include "standcal/estimator/plan.hpp"
#include "standcal/settings/accuracy_options.hpp"
#include "standcal/settings/check_options.hpp"
#include "standcal/settings/control_options.hpp"
#include "standcal/settings/hardware_options.hpp"
#include "standcal/settings/store_options.hpp"
#include "standcal/settings/verify_options.hpp"

namespace standcal::settings {

// `run:` — how each position is measured. Times are stand seconds (with a
// simulated stand, the simulator's time: wall time × time_scale), except
// io_recovery_s, which is wall seconds.
struct RunOptions {
  double settle_time_s = 2.0;            // encoders inside the deadband this long before acquiring
  double settle_timeout_s = 60.0;        // give up settling after this
  double dwell_s = 10.0;                 // acquisition per position (samples = dwell × sample rate)
  double angle_read_interval_s = 0.2;    // encoder reads during the dwell
  int max_attempts = 3;                  // measurements of one position before it is reported failed
  int max_consecutive_failed = 5;        // this many failed positions in a row stop the run (0 = never)
  bool remeasure_failed_at_end = false;  // positions failing max_attempts get max_attempts more at the end
  // After estimation, a residual larger than sigma allows (the consistency
  // check) has its position measured again and the estimates recomputed, up
  // to this many times; then the run fails as inconsistent. 0 = fail at once.
  int consistency_remeasure = 5;
  double io_recovery_s = 30;  // wall s: keep retrying a lost Modbus link / block port this long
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
  double g_model = 9.80665;             // ĝ in the block's unit (1 for g, counts per g for counts)
  std::string order = "nearest";        // nearest (short stand travel) | plan
  // A precomputed plan.yaml; empty: compute. LoadDaemonConfig resolves a
  // relative path against the configuration file's directory.
  std::string plan_file;
  std::string block_serial = "unknown";
  std::string stand = "unknown";
  static RunOptions FromYaml(const config::Section& run);
};

// `queue:` — what `standcal daemon` does with its run queue (docs/daemon.md §7).
struct QueueOptions {
  // A run that ends failed pauses the queue (with the reason) instead of
  // going on with the next item.
  bool stop_on_failure = false;
  // With an empty queue at start, the daemon submits this configuration's own
  // run (so `systemctl start standcal` calibrates as before the queue); false:
  // it starts idle and waits for `standcal submit`.
  bool run_at_start = true;
  static QueueOptions FromYaml(const config::Section& queue);
};

// The per-position times of a run's prediction from its `run:` keys: settle
// run.settle_time_s, dwell run.dwell_s, block settle run.block_settle_min_s
// + 2 × run.block_settle_window_s (the least the settle test can take: it
// compares two consecutive windows) or run.block_settle_min_s without windows.
// The axes' speeds and accelerations stay plan.speed_deg_s / plan.accel_deg_s2.
estimator::MotionOptions RunMotion(const estimator::MotionOptions& plan_motion, const RunOptions& run);

// One block on the fixture (block_entries.hpp): its serial, its plan options
// (the run's grid, σ and plan with its mounting and bounds) and its device.
struct BlockEntry {
  std::string serial;
  std::string key;  // "blocks[2]", or "block" for a file without `blocks:` (messages)
  estimator::PlanOptions plan;
  drivers::BlockOptions device;
};

struct DaemonConfig {
  std::string file;
  std::string text;  // the file's bytes (stored with the run, hashed)
  estimator::PlanOptions plan;
  estimator::CoarseOptions coarse;
  RunOptions run;
  VerifyOptions verify;  // `verify:` — positions after the plan that check the calibration
  HardwareOptions hardware;
  drivers::TurntableOptions turntable;
  drivers::BlockOptions block;
  // Every block on the fixture, 1 to kMaxBlocks (block_entries.hpp). The
  // first is also `plan` (its mounting and bounds), `block` and
  // run.block_serial, which is all a file without `blocks:` describes.
  std::vector<BlockEntry> blocks;
  CheckOptions checks;
  RunStoreOptions store;
  ControlSocketOptions control;
  bool control_configured = false;  // `control.socket_path` given explicitly
  QueueOptions queue;
  // run.plan_file, read by LoadDaemonConfig (a missing or malformed file is
  // a configuration error at start-up, like any other key).
  std::optional<estimator::Plan> plan_from_file;
  // `accuracy:` (accuracy_options.hpp): σ (plan.sigma) and run.dwell_s are
  // then chosen by the run from the block's measured noise; plan.sigma is
  // empty until then. accuracy->dwell_s holds the candidate dwells, already
  // limited to what the block and the checks allow.
  std::optional<AccuracyOptions> accuracy;
};
// Reads and checks the file, and the plan file it names. Throws
// config::ConfigError naming file, key and what is allowed.
DaemonConfig LoadDaemonConfig(const std::string& file);
// The same from text (e.g. the configuration stored with a run); `file` names
// it in messages. run.plan_file is neither resolved nor read.
DaemonConfig ParseDaemonConfig(const std::string& text, const std::string& file);

}  // namespace standcal::settings
