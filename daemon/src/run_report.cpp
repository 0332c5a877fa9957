// From a run's store to estimates and the report files (issue 4, step 5–6).
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>

#include "standcal/daemon/bench_time.hpp"
#include "standcal/daemon/report.hpp"
#include "standcal/daemon/run.hpp"

namespace standcal::daemon {

namespace {
namespace fs = std::filesystem;

int PlanIndexOf(const estimator::Plan& plan, double alpha, double beta) {
  for (size_t i = 0; i < plan.positions.size(); ++i)
    if (std::abs(plan.positions[i].alpha_deg - alpha) < 1e-9 && std::abs(plan.positions[i].beta_deg - beta) < 1e-9)
      return int(i);
  return -1;
}
}  // namespace

ReportOutcome BuildReport(const DaemonConfig& config, RunStore& store, const estimator::Plan& plan) {
  ReportOutcome out;
  out.report_dir = store.run_dir();
  auto planned = store.Plan();
  auto attempts = store.MeasuredPositions();
  auto completed = store.CompletedPositions();
  auto meta = store.Metadata();
  if (!planned.ok() || !attempts.ok() || !completed.ok() || !meta.ok()) {
    out.message = "the run's store cannot be read";
    return out;
  }

  // Averaged readings and reached angles of every passing position.
  std::vector<estimator::PositionMeasurement> measurements;
  for (const auto& m : completed.value()) {
    estimator::PositionMeasurement pm;
    pm.plan_index = PlanIndexOf(plan, m.planned_alpha_deg, m.planned_beta_deg);
    if (pm.plan_index < 0) {
      out.message = "stored position " + std::to_string(m.index + 1) + " is not in the run's plan";
      return out;
    }
    pm.alpha_deg = m.alpha.mean;
    pm.beta_deg = m.beta.mean;
    for (int k = 0; k < 3; ++k) pm.mean_reading(k) = m.accel[k].kept.mean;
    measurements.push_back(pm);
  }

  estimator::EstimationOptions options;
  options.g_model = config.run.g_model;
  options.sigma = config.plan.sigma;
  options.coarse = config.coarse;
  const bool all_measured = completed.value().size() == planned.value().size();
  estimator::EstimationResult result;
  if (all_measured) result = estimator::EstimateFromMeasurements(plan, measurements, options);

  // The simulator's truth, in the estimator's names (MODEL.md §8).
  if (config.hardware.backend == "simulated") {
    try {
      const YAML::Node truth = YAML::LoadFile((fs::path(store.run_dir()) / "truth.yaml").string());
      const YAML::Node targets = truth["targets"][estimator::ToString(config.plan.convention)];
      for (const auto& kv : targets) out.truth.push_back({kv.first.as<std::string>(), kv.second.as<double>()});
    } catch (const YAML::Exception&) {
      // No truth file (e.g. the simulator never started): the report has none.
    }
  }

  ReportData data;
  data.metadata.run_id = meta.value().run_id;
  data.metadata.block_serial = meta.value().block_serial;
  data.metadata.stand = meta.value().stand;
  data.metadata.config_hash = meta.value().config_hash;
  data.metadata.software_version = meta.value().software_version;
  data.metadata.started_utc = meta.value().created_utc;
  data.metadata.finished_utc = UtcNowIso8601();
  data.metadata.state = result.summary.ok ? "completed" : ToString(meta.value().state);
  data.metadata.coarse_calibration_used = result.summary.coarse_applied;
  data.metadata.convention = estimator::ToString(config.plan.convention);
  data.metadata.sigma = config.plan.sigma;
  data.metadata.accel_unit = config.block.unit == drivers::BlockUnit::kG ? "g" : config.block.unit == drivers::BlockUnit::kCounts ? "counts" : "m/s2";
  data.positions = ReportPositionsFromStore(planned.value(), attempts.value());
  data.bench_time = ReportBenchTimeOf(plan, store.run_dir());

  if (result.summary.ok) {
    // Residuals z − h(x̂) of the exact model at the estimate (the estimator's).
    for (auto& row : data.positions) {
      if (!row.measured || !row.passed) continue;
      const int plan_index = PlanIndexOf(plan, row.planned_alpha_deg, row.planned_beta_deg);
      for (const auto& r : result.residuals)
        if (r.plan_index == plan_index)
          for (int k = 0; k < 3; ++k) row.residual[k] = r.residual(k);
    }
    for (const auto& e : result.parameters) {
      ReportParameter p;
      p.name = e.name;
      p.estimate = e.estimate;
      p.guaranteed_error = e.guaranteed_error.value_or(std::nan(""));
      p.remainder_error = e.remainder_error;
      p.unit = e.unit;
      if (e.a_posteriori) {
        p.aposteriori_estimate = e.a_posteriori->estimate;
        p.aposteriori_half_width = e.a_posteriori->half_width;
      }
      for (const auto& [name, value] : out.truth)
        if (name == e.name) p.truth = value;
      p.least_squares_estimate = e.least_squares_estimate;
      if (config.plan.sigma) p.least_squares_worst_case_error = e.least_squares_error_sigma * *config.plan.sigma;
      data.parameters.push_back(p);
    }
    const auto& c = result.consistency;
    ReportConsistency rc;
    rc.checked = c.checked;
    rc.sigma_min = c.sigma_min;
    rc.sigma_min_lower = c.sigma_min_lower;
    rc.ratio = c.ratio;
    rc.measurements = c.measurements;
    rc.consistent = c.consistent;
    rc.active_positions = c.active_positions;
    data.consistency = rc;
    data.fine_stage = ReportFineStage{result.fine.iterations, result.fine.converged, result.fine.remainder_max,
                                      result.fine.remainder_max_sigma};
    data.assumption_violations = result.violations;
    if (!result.Trustworthy()) data.metadata.state = ToString(meta.value().state);
    out.estimates = result.parameters;
    out.coarse_applied = result.summary.coarse_applied;
  }
  auto written = WriteReport(data, store.run_dir());
  if (!written.ok()) {
    out.message = "cannot write the report: " + written.error().message;
    return out;
  }
  if (!all_measured) {
    out.message = "not every planned position has a passing measurement";
    return out;
  }
  if (!result.summary.ok) {
    out.message = result.summary.message;
    return out;
  }
  out.ok = true;
  out.message = result.summary.BriefReport();
  out.estimation = std::move(result);
  return out;
}

}  // namespace standcal::daemon
