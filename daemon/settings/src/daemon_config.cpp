// Parsing the whole configuration file once, at start-up (exceptions allowed
// here only; the run loop works with the validated structs).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "standcal/settings/block_entries.hpp"
#include "standcal/settings/config_file.hpp"
#include "standcal/settings/daemon_config.hpp"

namespace standcal::settings {

RunOptions RunOptions::FromYaml(const config::Section& s) {
  s.RejectUnknownKeys({"settle_time_s", "settle_timeout_s", "dwell_s", "angle_read_interval_s", "max_attempts",
                       "max_consecutive_failed", "io_recovery_s", "remeasure_failed_at_end", "consistency_remeasure",
                       "g_model", "order", "plan_file", "block_serial", "stand", "block_settle_min_s",
                       "block_settle_window_s", "block_settle_max_change_sigma", "block_settle_timeout_s"});
  RunOptions o;
  o.settle_time_s = s.Number("settle_time_s", o.settle_time_s, 0.0, 3600.0);
  o.settle_timeout_s = s.Number("settle_timeout_s", o.settle_timeout_s, 0.001, 36000.0);
  o.dwell_s = s.Number("dwell_s", o.dwell_s, 0.01, 36000.0);
  o.angle_read_interval_s = s.Number("angle_read_interval_s", o.angle_read_interval_s, 1e-4, 3600.0);
  o.max_attempts = int(s.Integer("max_attempts", o.max_attempts, 1, 100));
  o.max_consecutive_failed = int(s.Integer("max_consecutive_failed", o.max_consecutive_failed, 0, 100000));
  o.remeasure_failed_at_end = s.Boolean("remeasure_failed_at_end", o.remeasure_failed_at_end);
  o.consistency_remeasure = int(s.Integer("consistency_remeasure", o.consistency_remeasure, 0, 1000));
  o.io_recovery_s = s.Number("io_recovery_s", o.io_recovery_s, 0.0, 86400.0);
  o.g_model = s.Number("g_model", o.g_model, 1e-9);
  o.order = s.Choice("order", {"nearest", "plan"}, o.order);
  o.plan_file = s.String("plan_file", "");
  o.block_serial = s.String("block_serial", o.block_serial);
  o.stand = s.String("stand", o.stand);
  o.block_settle_min_s = s.Number("block_settle_min_s", o.block_settle_min_s, 0.0, 36000.0);
  o.block_settle_window_s = s.Number("block_settle_window_s", o.block_settle_window_s, 0.0, 3600.0);
  o.block_settle_max_change_sigma =
      s.Number("block_settle_max_change_sigma", o.block_settle_max_change_sigma, 0.01, 100.0);
  o.block_settle_timeout_s = s.Number("block_settle_timeout_s", o.block_settle_timeout_s, 0.0, 86400.0);
  // Two windows are the least the consecutive-means test needs.
  if (o.block_settle_window_s > 0 && o.block_settle_timeout_s < o.block_settle_min_s + 2 * o.block_settle_window_s)
    s.Fail("block_settle_timeout_s", "must be at least run.block_settle_min_s + 2 × run.block_settle_window_s (" +
                                         std::to_string(o.block_settle_min_s + 2 * o.block_settle_window_s) +
                                         " s): the settle test compares two consecutive windows");
  if (o.settle_timeout_s <= o.settle_time_s)
    s.Fail("settle_timeout_s", "must be greater than run.settle_time_s (" + std::to_string(o.settle_time_s) + ")");
  if (o.angle_read_interval_s > o.dwell_s)
    s.Fail("angle_read_interval_s", "must not exceed run.dwell_s (" + std::to_string(o.dwell_s) + ")");
  return o;
}

estimator::MotionOptions RunMotion(const estimator::MotionOptions& plan_motion, const RunOptions& run) {
  estimator::MotionOptions m = plan_motion;
  m.settle_s = run.settle_time_s;
  m.dwell_s = run.dwell_s;
  m.block_settle_s = run.block_settle_min_s + (run.block_settle_window_s > 0 ? 2 * run.block_settle_window_s : 0.0);
  return m;
}

namespace {

// The candidate dwells of `accuracy:` within what every position needs: the
// checks' min_samples kept after the largest transient cut, min_angle_samples
// encoder reads; and at most characterisation_s / kCharacterisationPerDwell
// so that the Allan deviation at the dwell averages several pairs.
void LimitCandidateDwells(DaemonConfig& c, const config::Section& accuracy) {
  AccuracyOptions& a = *c.accuracy;
  if (a.coverage < c.checks.sigma_coverage)
    accuracy.Fail("coverage",
                  "at least checks.sigma_coverage (" + std::to_string(c.checks.sigma_coverage) +
                      "): every position is refused when σ does not cover that many standard errors of its mean");
  const double rate = c.block.sample_rate_hz;
  const double kept = 1.0 - c.checks.transient_max_fraction;
  const double lo =
      std::max({double(c.checks.min_samples) / (kept * rate),
                double(c.checks.min_angle_samples) * c.run.angle_read_interval_s, c.run.angle_read_interval_s});
  const double hi = a.characterisation_s / AccuracyOptions::kCharacterisationPerDwell;
  auto number = [](double v) { return fmt::format("{:g}", v); };
  const std::string range =
      "dwells in [" + number(lo) + ", " + number(hi) +
      "] s: at least checks.min_samples / ((1 − checks.transient_max_fraction) × the block's rate) and "
      "checks.min_angle_samples × run.angle_read_interval_s; at most accuracy.characterisation_s / " +
      number(AccuracyOptions::kCharacterisationPerDwell);
  a.min_dwell_s = lo;
  a.max_dwell_s = hi;
  if (a.ContinuousDwell() && lo > hi * (1 + 1e-12))
    accuracy.Fail("characterisation_s", "no dwell fits: " + range + "; lengthen characterisation_s");
  if (!a.dwell_s.empty()) {
    for (double d : a.dwell_s)
      if (d < lo * (1 - 1e-12) || d > hi * (1 + 1e-12)) accuracy.Fail("dwell_s", range);
    return;
  }
  for (double d : AccuracyOptions::kDefaultDwells)
    if (d >= lo && d <= hi) a.dwell_s.push_back(d);
  if (a.dwell_s.empty() && !a.ContinuousDwell())
    accuracy.Fail("characterisation_s", std::string("no dwell of the default ladder fits: ") + range +
                                            "; lengthen characterisation_s or give accuracy.dwell_s");
}

}  // namespace

DaemonConfig LoadDaemonConfig(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw config::ConfigError(file, "(file)", "cannot open the file for reading");
  std::stringstream text;
  text << in.rdbuf();
  DaemonConfig c = ParseDaemonConfig(text.str(), file);
  if (!c.run.plan_file.empty()) {
    // Relative to the configuration file, not to wherever standcal was started.
    namespace fs = std::filesystem;
    fs::path plan = c.run.plan_file;
    if (plan.is_relative()) plan = fs::absolute(fs::path(file)).parent_path() / plan;
    plan = plan.lexically_normal();
    std::ifstream probe(plan, std::ios::binary);
    if (!probe)
      throw config::ConfigError(file, "run.plan_file",
                                "a readable plan.yaml (from `standcal plan`); cannot open " + plan.string() + ": " +
                                    std::strerror(errno) +
                                    " (a relative path is relative to the configuration file's directory)");
    c.run.plan_file = plan.string();
    c.plan_from_file = estimator::PlanFromYaml(config::Section::LoadFile(plan.string()), c.plan);
  }
  return c;
}

QueueOptions QueueOptions::FromYaml(const config::Section& s) {
  s.RejectUnknownKeys({"stop_on_failure", "run_at_start"});
  QueueOptions o;
  o.stop_on_failure = s.Boolean("stop_on_failure", o.stop_on_failure);
  o.run_at_start = s.Boolean("run_at_start", o.run_at_start);
  return o;
}

DaemonConfig ParseDaemonConfig(const std::string& text, const std::string& file) {
  DaemonConfig c;
  c.file = file;
  c.text = text;
  const auto root = config::Section::LoadString(c.text, file);
  RejectUnknownTopLevelKeys(root);
  // A run plans jointly with the quick search unless `plan:` says otherwise (PlanDefaults).
  c.plan = estimator::PlanOptions::FromYaml(root, estimator::PlanOptions::kAdmissibilityScanMaxPoints,
                                            estimator::PlanDefaults::ForRun());

  const config::Section coarse = root.Child("coarse");
  coarse.RejectUnknownKeys({"enabled", "force", "scale_threshold"});
  c.coarse.enabled = coarse.Boolean("enabled", c.coarse.enabled);
  c.coarse.force = coarse.Boolean("force", c.coarse.force);
  c.coarse.scale_threshold = coarse.Number("scale_threshold", c.coarse.scale_threshold, 1e-9, 0.5);

  c.run = RunOptions::FromYaml(root.Child("run"));
  c.verify = VerifyOptions::FromYaml(root.Child("verify"));
  // The prediction of the bench time uses what the run does at each position.
  c.plan.motion = RunMotion(c.plan.motion, c.run);
  const std::vector<BlockPlanEntry> entries = ReadBlockEntries(root, c.plan, c.run.block_serial);
  c.plan = entries.front().plan;
  c.run.block_serial = entries.front().serial;
  c.hardware = HardwareOptions::FromYaml(root.Child("hardware"));
  // A simulated stand carries the configured blocks: one simulated block per
  // `blocks:` entry, in the same order (docs/configuration.md, "Several
  // blocks"); a block the simulator does not serve could never be read.
  if (c.hardware.Simulated() && c.hardware.simulator.BlockCount() != entries.size()) {
    const size_t n = c.hardware.simulator.BlockCount();
    root.Child("hardware")
        .Child("simulator")
        .Fail("blocks", "one simulated block per blocks: entry with hardware.backend " +
                            std::string(ToString(c.hardware.backend)) + ": the configuration lists " +
                            std::to_string(entries.size()) + " block" + (entries.size() == 1 ? "" : "s") +
                            " but the simulator has " + std::to_string(n) +
                            " (give hardware.simulator.blocks: a list of " + std::to_string(entries.size()) +
                            " entries, in the order of blocks:)");
  }
  YAML::Node turntable = YAML::Clone(root.Child("turntable").node());
  std::vector<YAML::Node> devices;
  std::vector<std::string> device_keys;
  for (size_t i = 0; i < entries.size(); ++i) {
    YAML::Node device = YAML::Clone(entries[i].device);
    YAML::Node unused_turntable = YAML::Clone(root.Child("turntable").node());
    FillSimulatedDeviceSections(c.hardware, file, i == 0 ? turntable : unused_turntable, device, i);
    devices.push_back(device);
    device_keys.push_back(entries[i].key == "block" ? "block" : entries[i].key + ".block");
  }
  c.turntable = drivers::TurntableOptions::FromYaml(config::Section(file, "turntable", turntable));
  std::vector<config::Section> device_sections;
  for (size_t i = 0; i < devices.size(); ++i) device_sections.emplace_back(file, device_keys[i], devices[i]);
  // The blocks' own sections first: a bad block.format is reported at its
  // key, not as the simulator's copy of it.
  for (size_t i = 0; i < entries.size(); ++i)
    c.blocks.push_back(
        {entries[i].serial, entries[i].key, entries[i].plan, drivers::BlockOptions::FromYaml(device_sections[i])});
  ServeConfiguredDevices(c.hardware, config::Section(file, "turntable", turntable), device_sections);
  c.block = c.blocks.front().device;
  c.checks = CheckOptions::FromYaml(root.Child("checks"));
  // The converter's limit in the block's format (docs/protocols.md §2: int32
  // counts for the default frame; a 24-bit format's channel range; none for
  // decimal lines or floats).
  if (std::isnan(c.checks.accel_abs_max) && std::isfinite(c.block.format.ChannelLimitCounts()))
    c.checks.accel_abs_max = c.block.format.ChannelLimitCounts() * std::abs(c.block.scale) * (1 - 1e-12);
  c.store = RunStoreOptions::FromYaml(root.Child("store"));
  const config::Section control = root.Child("control");
  c.control = ControlSocketOptions::FromYaml(control);
  c.control_configured = control.Has("socket_path");
  c.queue = QueueOptions::FromYaml(root.Child("queue"));
  if (root.Has("accuracy")) {
    const config::Section accuracy = root.Child("accuracy");
    c.accuracy = AccuracyOptions::FromYaml(accuracy);
    if (c.plan.sigma)
      root.Fail("sigma",
                "must not be given together with accuracy: (with accuracy: σ is derived from the block's "
                "measured noise for the chosen dwell, docs/estimator.md); remove one of them");
    LimitCandidateDwells(c, accuracy);
  } else if (!c.plan.sigma) {
    root.Fail("sigma",
              "required for a run: the bound on the averaged measurement error, fractions of g "
              "(e.g. 2.0e-5); every guaranteed error is sigma times the estimator's sum of |weights| "
              "(or give accuracy: to have it derived from the block's noise)");
  }

  // Cross-section consistency.
  const double min_step = std::min(c.plan.grid.alpha.step_deg, c.plan.grid.beta.step_deg);
  if (c.turntable.deadband_deg >= min_step / 2)
    root.Child("turntable")
        .Fail("deadband_deg", "must be smaller than half the grid step (" + std::to_string(min_step / 2) +
                                  "°) so neighbouring positions stay distinct");
  const double dwell_samples = std::floor(c.run.dwell_s * c.block.sample_rate_hz + 1e-9);
  if (double(c.checks.min_samples) > dwell_samples)
    root.Child("checks").Fail("min_samples",
                              "must not exceed the samples per dwell (run.dwell_s × the block's sample rate = " +
                                  std::to_string(long(dwell_samples)) + "): no position could ever pass");
  if (c.run.block_settle_window_s > 0 && c.run.block_settle_window_s * c.block.sample_rate_hz < 10)
    root.Child("run").Fail("block_settle_window_s", "must hold at least 10 samples (× the block's sample rate " +
                                                        std::to_string(c.block.sample_rate_hz) + " Hz), or be 0 (off)");
  const double angle_reads = std::floor(c.run.dwell_s / c.run.angle_read_interval_s + 1e-9);
  if (double(c.checks.min_angle_samples) > angle_reads)
    root.Child("checks").Fail("min_angle_samples",
                              "must not exceed the encoder reads per dwell (run.dwell_s / "
                              "run.angle_read_interval_s = " +
                                  std::to_string(long(angle_reads)) + "): no position could ever pass");
  // ĝ is in the readings' unit (docs/protocols.md §3, "block.unit and
  // run.g_model"): an error in it goes into every scale factor, so it is not
  // guessed for g or counts, and a value that cannot be gravity in the unit
  // is refused (it would fail every position's plausibility check).
  const config::Section run_section = root.Child("run");
  const std::string unit = drivers::ToString(c.block.unit);
  if (c.block.unit != drivers::BlockUnit::kMetresPerSecond2 && !run_section.Has("g_model"))
    run_section.Fail("g_model", "required when block.unit is " + unit + ": the local gravity in the block's unit (" +
                                    (c.block.unit == drivers::BlockUnit::kG
                                         ? "g_local / 9.80665 when the block's g is standard gravity, e.g. 1.000915"
                                         : "g_local / the block's LSB in m/s2 per count") +
                                    "; docs/protocols.md §3)");
  const double g_lo = c.block.unit == drivers::BlockUnit::kG ? 0.98 : 9.7;
  const double g_hi = c.block.unit == drivers::BlockUnit::kG ? 1.02 : 9.9;
  if (c.block.unit != drivers::BlockUnit::kCounts && !(c.run.g_model >= g_lo && c.run.g_model <= g_hi))
    run_section.Fail("g_model", "must be the local gravity in block.unit " + unit + " (" + std::to_string(g_lo) + ".." +
                                    std::to_string(g_hi) + "; docs/protocols.md §3), got " +
                                    std::to_string(c.run.g_model));
  if (c.hardware.Simulated() && c.hardware.simulator.gravity.g_model != c.run.g_model)
    root.Child("run").Fail("g_model", "must equal hardware.simulator.gravity.g_model (" +
                                          std::to_string(c.hardware.simulator.gravity.g_model) +
                                          ") so estimates and the simulator's truth use the same ĝ");
  return c;
}

}  // namespace standcal::settings
