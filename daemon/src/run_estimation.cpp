// Estimate: the run's stored positions → estimates, residuals, consistency.
#include "standcal/daemon/run_estimation.hpp"

#include <cmath>
#include <cstdio>

namespace standcal::daemon {

namespace {

int PlanIndexOf(const estimator::Plan& plan, double alpha, double beta) {
  for (size_t i = 0; i < plan.positions.size(); ++i)
    if (std::abs(plan.positions[i].alpha_deg - alpha) < 1e-9 && std::abs(plan.positions[i].beta_deg - beta) < 1e-9)
      return int(i);
  return -1;
}

std::string Format(const char* format, double a, double b, double c = 0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, format, a, b, c);
  return buf;
}

struct Linearised {
  int index;
  Eigen::Matrix<double, 3, estimator::kNumParameters> F;
  Eigen::Vector3d z;
};

// z and F of every completed position at its reached angles (MODEL.md §2–3).
std::vector<Linearised> Linearise(const DaemonConfig& config, const estimator::Plan& plan,
                                  const std::vector<MeasuredPosition>& completed) {
  std::vector<Linearised> out;
  for (const auto& m : completed) {
    const Eigen::Vector3d f(m.accel[0].kept.mean, m.accel[1].kept.mean, m.accel[2].kept.mean);
    if (!f.allFinite() || !std::isfinite(m.reached_alpha_deg) || !std::isfinite(m.reached_beta_deg)) continue;
    out.push_back({m.index,
                   estimator::Regressors(plan.options.Q, m.reached_alpha_deg * estimator::kDegToRad,
                                         m.reached_beta_deg * estimator::kDegToRad),
                   estimator::MeasurementZ(f, config.run.g_model, plan.options.Q, m.reached_alpha_deg,
                                           m.reached_beta_deg)});
  }
  return out;
}

ConsistencyResult CheckConsistency(const DaemonConfig& config, const estimator::Plan& plan, const RunEstimation& e,
                                   const std::vector<Linearised>& positions, const estimator::Matrix18& Ainv,
                                   const std::set<int>& not_suspects) {
  ConsistencyResult c;
  const double sigma = *config.plan.sigma;
  estimator::Vector18 bound;
  for (size_t k = 0; k < plan.targets.size(); ++k)
    bound(long(k)) = e.result.parameters[k].guaranteed_error.value_or(std::nan(""));
  if (!bound.allFinite()) return c;
  for (size_t p = 0; p < positions.size(); ++p) {
    const auto& r = e.residuals[p].residual;
    const Eigen::Matrix<double, 3, estimator::kNumParameters> G = positions[p].F * Ainv;
    for (int i = 0; i < 3; ++i) {
      const double allowed = sigma + G.row(i).cwiseAbs().dot(bound.cwiseAbs());
      const double ratio = std::abs(r[size_t(i)]) / allowed;
      if (ratio > c.worst_ratio) {
        c.worst_ratio = ratio;
        c.worst_index = positions[p].index;
        c.worst = Format("position %.0f accelerometer %.0f: residual %.3g", positions[p].index + 1, i + 1,
                         std::abs(r[size_t(i)])) +
                  Format(", allowed %.3g", allowed, 0);
      }
    }
  }
  c.checked = true;
  std::vector<Eigen::Matrix<double, 3, estimator::kNumParameters>> F;
  std::vector<Eigen::Vector3d> z;
  for (const auto& p : positions) {
    F.push_back(p.F);
    z.push_back(p.z);
  }
  const std::vector<double> deletion = estimator::DeletionResiduals(F, z);
  double best = -1;
  for (size_t k = 0; k < deletion.size(); ++k) {
    if (!std::isfinite(deletion[k]) || not_suspects.count(positions[k].index)) continue;
    if (deletion[k] > best) {
      best = deletion[k];
      c.suspect_index = positions[k].index;
      c.suspect_deletion_residual = deletion[k] / sigma;
    }
  }
  if (c.suspect_index < 0 && !not_suspects.count(c.worst_index)) c.suspect_index = c.worst_index;
  return c;
}

}  // namespace

std::string ConsistencyResult::Problem(double sigma) const {
  if (consistent()) return "";
  return "the measurements are inconsistent with sigma = " + std::to_string(sigma) + " (" + worst +
         ", the most a residual can be if every measurement error is within sigma): an error the position "
         "checks did not catch (a slow warm-up or drift, an offset that changed between positions) — the "
         "estimates and their bounds are not trustworthy; see the residuals in the report";
}

RunEstimation EstimateRun(const DaemonConfig& config, const estimator::Plan& plan,
                          const std::vector<MeasuredPosition>& completed, size_t planned_count,
                          const std::set<int>& not_suspects) {
  RunEstimation e;
  // Averaged readings and reached angles of every passing position.
  std::vector<estimator::PositionMeasurement> measurements;
  for (const auto& m : completed) {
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
  // A coarse calibration corrects the readings first; residuals of the
  // uncorrected readings would say nothing, so there are none then.
  if (e.result.summary.coarse_applied || plan.targets.size() != size_t(estimator::kNumParameters) ||
      e.result.parameters.size() != plan.targets.size())
    return e;
  // x̂ = A⁻¹ l̂: the 18 targets determine x̄.
  estimator::Matrix18 A;
  estimator::Vector18 l;
  for (size_t k = 0; k < plan.targets.size(); ++k) {
    A.row(long(k)) = plan.targets[k].target.a.transpose();
    l(long(k)) = e.result.parameters[k].estimate;
  }
  const auto lu = A.fullPivLu();
  const estimator::Vector18 x = lu.solve(l);
  const std::vector<Linearised> positions = Linearise(config, plan, completed);
  for (const auto& p : positions) {
    const Eigen::Vector3d r = p.z - p.F * x;
    e.residuals.push_back({p.index, {r(0), r(1), r(2)}});
  }
  if (config.plan.sigma && lu.isInvertible())
    e.consistency = CheckConsistency(config, plan, e, positions, lu.inverse(), not_suspects);
  return e;
}

}  // namespace standcal::daemon
