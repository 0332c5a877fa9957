// Estimate: the run's stored positions → estimates, residuals, consistency.
#include "standcal/run/run_estimation.hpp"

#include <cmath>
#include <cstdio>

namespace standcal::run {

namespace {

int PlanIndexOf(const estimator::Plan& plan, double alpha, double beta) {
  for (size_t i = 0; i < plan.positions.size(); ++i)
    if (std::abs(plan.positions[i].alpha_deg - alpha) < 1e-9 && std::abs(plan.positions[i].beta_deg - beta) < 1e-9)
      return int(i);
  return -1;
}

}  // namespace

RunEstimation EstimateRun(const settings::DaemonConfig& config, const estimator::Plan& plan,
                          const std::vector<store::MeasuredPosition>& completed, size_t planned_count,
                          const std::set<int>& not_suspects) {
  RunEstimation e;
  // Averaged readings and reached angles of every passing position.
  // Positions from the plan's size on are verification positions: measured
  // like the others, never estimated from (verification.hpp).
  std::vector<estimator::PositionMeasurement> measurements;
  std::vector<store::MeasuredPosition> verification;
  for (const auto& m : completed) {
    if (m.index >= int(plan.positions.size())) {
      verification.push_back(m);
      continue;
    }
    estimator::PositionMeasurement pm;
    pm.plan_index = PlanIndexOf(plan, m.planned_alpha_deg, m.planned_beta_deg);
    if (pm.plan_index < 0) {
      e.message = "stored position " + std::to_string(m.index + 1) + " is not in the run's plan";
      return e;
    }
    pm.alpha_deg = m.alpha.mean;
    pm.beta_deg = m.beta.mean;
    for (int k = 0; k < 3; ++k) pm.mean_reading(k) = m.accel[k].kept.mean;
    measurements.push_back(pm);
  }
  e.all_measured = completed.size() == planned_count;
  if (!e.all_measured) {
    e.message = "not every planned position has a passing measurement";
    return e;
  }
  estimator::EstimationOptions options;
  options.g_model = config.run.g_model;
  options.sigma = config.plan.sigma;
  options.coarse = config.coarse;
  e.result = estimator::EstimateFromMeasurements(plan, measurements, options);
  if (!e.result.summary.ok) {
    e.message = e.result.summary.message;
    return e;
  }
  e.verification = VerifyCalibration(config, e.result, verification, int(planned_count) - int(plan.positions.size()));
  for (const auto& r : e.result.residuals)
    e.residuals.push_back({r.plan_index, {r.residual(0), r.residual(1), r.residual(2)}});
  // The verdict, and what to measure again.
  ConsistencyResult& c = e.consistency;
  const auto& test = e.result.consistency;
  c.checked = test.checked;
  c.ratio = test.ratio;
  c.measurements = test.measurements;
  if (e.result.Trustworthy()) return e;
  c.problem = e.result.Problem();
  std::vector<int> candidates;
  if (test.checked && !test.consistent) candidates = test.active_positions;
  if (e.result.coarse_outlier_position >= 0) candidates.push_back(e.result.coarse_outlier_position);
  c.remeasurable = !candidates.empty();
  double best = -1;
  for (int pos : candidates) {
    if (pos < 0 || not_suspects.count(pos)) continue;
    double d = 0;
    for (const auto& r : e.result.residuals)
      if (r.plan_index == pos && std::isfinite(r.deletion_residual_sigma)) d = r.deletion_residual_sigma;
    if (d > best) {
      best = d;
      c.suspect_index = pos;
      c.suspect_deletion_residual = d;
    }
  }
  return e;
}

}  // namespace standcal::run
