// Report: from a run's store and estimation to the report files. Nothing is
// estimated here (run_estimation.cpp does that, once).
#include "standcal/run/run_report.hpp"

#include <cmath>

#include "standcal/planning/accuracy_record.hpp"
#include "standcal/planning/bench_time.hpp"
#include "standcal/report/bench_time_section.hpp"
#include "standcal/report/report.hpp"

namespace standcal::run {

namespace {

report::ReportVerification ReportVerificationOf(const VerificationResult& v) {
  report::ReportVerification rv;
  rv.positions = v.expected_positions;
  rv.unit = v.unit;
  rv.error = v.error;
  rv.pass = v.pass();
  auto array = [](const Eigen::Vector3d& x) {
    return std::array<double, checks::kNumAccelerometers>{x(0), x(1), x(2)};
  };
  for (const VerificationPoint& p : v.points)
    rv.points.push_back({p.index, p.alpha_deg, p.beta_deg, array(p.compensated), array(p.expected), array(p.residual),
                         array(p.bound), p.residual_norm, p.bound_norm, p.pass});
  return rv;
}

}  // namespace

ReportOutcome BuildReport(const settings::DaemonConfig& config, const store::RunStore& store,
                          const estimator::Plan& plan, const RunEstimation& estimation,
                          const std::vector<std::pair<std::string, double>>& truth,
                          std::optional<store::RunState> ending) {
  ReportOutcome out;
  out.report_dir = store.run_dir();
  auto planned = store.Plan();
  auto attempts = store.MeasuredPositions();
  auto meta = store.Metadata();
  if (!planned.ok() || !attempts.ok() || !meta.ok()) {
    out.message = "the run's store cannot be read";
    return out;
  }
  const estimator::EstimationResult& result = estimation.result;
  report::ReportData data;
  data.metadata.run_id = meta->run_id;
  data.metadata.block_serial = meta->block_serial;
  data.metadata.stand = meta->stand;
  data.metadata.config_hash = meta->config_hash;
  data.metadata.software_version = meta->software_version;
  data.metadata.started_utc = meta->created_utc;
  data.metadata.finished_utc = store::UtcNowIso8601();
  const store::RunState state = ending.value_or(meta->state);
  data.metadata.state = ToString(state);
  if (!ending && state != store::RunState::kCompleted) data.metadata.failure_reason = meta->failure_reason;
  data.metadata.coarse_calibration_used = result.summary.coarse_applied;
  data.metadata.convention = estimator::ToString(config.plan.convention);
  data.metadata.sigma = config.plan.sigma;
  data.metadata.accel_unit = drivers::ToString(config.block.unit);
  data.positions = report::ReportPositionsFromStore(planned.value(), attempts.value());
  data.bench_time = report::ReportBenchTimeOf(
      planning::PlanTimedWithVerification(plan, planned.value(), config.plan.motion), store.run_dir());
  if (config.accuracy)
    if (auto choice = planning::LoadAccuracyChoice(store.run_dir()); choice.ok())
      data.accuracy = std::move(choice).value();
  if (estimation.ok()) {
    for (auto& row : data.positions) {
      if (!row.measured || !row.passed) continue;
      for (const auto& r : estimation.residuals)
        if (r.index == row.index) row.residual = r.residual;
    }
    for (const auto& e : result.parameters) {
      report::ReportParameter p;
      p.name = e.name;
      p.estimate = e.estimate;
      p.guaranteed_error = e.guaranteed_error.value_or(std::nan(""));
      p.remainder_error = e.remainder_error;
      p.unit = e.unit;
      if (e.a_posteriori) {
        p.aposteriori_estimate = e.a_posteriori->estimate;
        p.aposteriori_half_width = e.a_posteriori->half_width;
      }
      for (const auto& [name, value] : truth)
        if (name == e.name) p.truth = value;
      p.least_squares_estimate = e.least_squares_estimate;
      if (config.plan.sigma) p.least_squares_worst_case_error = e.least_squares_error_sigma * *config.plan.sigma;
      data.parameters.push_back(p);
    }
    const auto& c = result.consistency;
    report::ReportConsistency rc;
    rc.checked = c.checked;
    rc.sigma_min = c.sigma_min;
    rc.sigma_min_lower = c.sigma_min_lower;
    rc.ratio = c.ratio;
    rc.measurements = c.measurements;
    rc.consistent = c.consistent;
    rc.active_positions = c.active_positions;
    data.consistency = rc;
    data.fine_stage = report::ReportFineStage{result.fine.iterations, result.fine.converged, result.fine.remainder_max,
                                              result.fine.remainder_max_sigma};
    data.assumption_violations = result.violations;
    if (estimation.verification.active()) data.verification = ReportVerificationOf(estimation.verification);
  }
  auto written = report::WriteReport(data, store.run_dir());
  if (!written.ok()) {
    out.message = "cannot write the report: " + written.error().message;
    return out;
  }
  out.written = true;
  if (!estimation.ok()) {
    out.message = estimation.message;
    return out;
  }
  out.ok = true;
  out.message = result.summary.BriefReport();
  return out;
}

}  // namespace standcal::run
