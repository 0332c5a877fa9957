#include "standcal/estimator/estimates.hpp"

#include <cmath>
#include <limits>
#include <cstdio>
#include <map>

namespace standcal::estimator {

Eigen::Vector3d MeasurementZ(const Eigen::Vector3d& mean_reading, double g_model,
                             const Eigen::Matrix3d& Q, double alpha_deg, double beta_deg) {
  const Eigen::Vector3d M = Q * NominalForce(alpha_deg * kDegToRad, beta_deg * kDegToRad);
  return (mean_reading - g_model * M) / g_model;
}

std::string CoarseOptions::Validate() const {
  if (!(scale_threshold > 0) || scale_threshold > 0.5) return "coarse.scale_threshold must be in (0, 0.5]";
  return "";
}

std::string EstimationOptions::Validate() const {
  if (!(g_model > 0)) return "g_model must be > 0";
  if (sigma && !(*sigma > 0)) return "sigma must be > 0";
  return coarse.Validate();
}

Eigen::Vector3d CoarseCalibration::Correct(const Eigen::Vector3d& reading) const {
  return (reading - bias).cwiseQuotient(scale);
}

std::string EstimationSummary::BriefReport() const {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s: %d targets from %d positions; coarse calibration %s; "
                "max change of guaranteed error at reached angles %.3g%%%s%s",
                ok ? "OK" : "FAILED", targets, positions_used, coarse_applied ? "applied" : "not needed",
                100 * max_error_change, message.empty() ? "" : "; ", message.c_str());
  return buf;
}

namespace {

struct MeasuredPoint {
  int position;  // index into Plan::positions
  int group;
};

// The affine map x̄ = C x̄' + d from the parameters of the coarse-corrected
// readings (x̄') to those of the raw readings (x̄), first order (see
// EstimateFromMeasurements): U = S(I + U') − I, w = S w' + b/ĝ, v = v'.
void CoarseComposition(const CoarseCalibration& coarse, double g_model, Vector18& c, Vector18& d) {
  c.setOnes();
  d.setZero();
  for (int p = 0; p < 3; ++p) {
    const double s = coarse.scale(p);
    for (bool positive : {true, false}) {
      c(ScaleIndex(p, positive)) = s;
      d(ScaleIndex(p, positive)) = s - 1.0;
    }
    for (int j = 0; j < 3; ++j)
      if (j != p) c(OffDiagonalIndex(p, j)) = s;
    c(BiasIndex(p)) = s;
    d(BiasIndex(p)) = coarse.bias(p) / g_model;
  }
}

}  // namespace

EstimationResult EstimateFromMeasurements(const Plan& plan,
                                          const std::vector<PositionMeasurement>& positions,
                                          const EstimationOptions& options) {
  EstimationResult result;
  EstimationSummary& summary = result.summary;
  if (auto e = options.Validate(); !e.empty()) {
    summary.message = e;
    return result;
  }
  const Eigen::Matrix3d& Q = plan.options.Q;
  const int n_targets = int(plan.targets.size());
  if (n_targets != kNumParameters) {
    summary.message = "the plan has " + std::to_string(n_targets) + " targets; all 18 are needed";
    return result;
  }

  // Measurements by plan position.
  std::map<int, const PositionMeasurement*> measured;
  for (const auto& m : positions) {
    if (m.plan_index < 0 || m.plan_index >= int(plan.positions.size())) {
      summary.message = "measurement for plan position " + std::to_string(m.plan_index) +
                        " which the plan does not have";
      return result;
    }
    measured[m.plan_index] = &m;
  }
  auto position_of = [&](double a, double b) {
    for (size_t i = 0; i < plan.positions.size(); ++i)
      if (std::abs(plan.positions[i].alpha_deg - a) < 1e-9 && std::abs(plan.positions[i].beta_deg - b) < 1e-9)
        return int(i);
    return -1;
  };

  // J: every (position, group) that some target's estimator uses; W: planned weights.
  std::vector<MeasuredPoint> points;
  std::map<std::pair<int, int>, int> point_index;
  std::vector<std::vector<std::pair<int, double>>> target_weights(n_targets);
  for (int k = 0; k < n_targets; ++k)
    for (const auto& w : plan.targets[k].weights) {
      const int pos = position_of(w.alpha_deg, w.beta_deg);
      if (pos < 0 || !measured.count(pos)) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "position alpha %.6g°, beta %.6g° (used by %s) was not measured",
                      w.alpha_deg, w.beta_deg, plan.targets[k].target.name.c_str());
        summary.message = buf;
        return result;
      }
      auto [it, inserted] = point_index.try_emplace({pos, w.group}, int(points.size()));
      if (inserted) points.push_back({pos, w.group});
      target_weights[k].push_back({it->second, w.weight});
    }
  const int J = int(points.size());
  summary.positions_used = int(measured.size());

  // Coarse calibration first (MODEL.md §7.3), on every measured position.
  if (options.coarse.enabled) {
    result.coarse = FitCoarseCalibration(positions, options.g_model, options.coarse);
    summary.coarse_applied = result.coarse.needed;
  }
  const bool coarse = summary.coarse_applied;

  // z and the regressors at the reached angles.
  std::map<int, Eigen::Vector3d> z_of;
  for (const auto& [pos, m] : measured) {
    const Eigen::Vector3d f = coarse ? result.coarse.Correct(m->mean_reading) : m->mean_reading;
    z_of[pos] = MeasurementZ(f, options.g_model, Q, m->alpha_deg, m->beta_deg);
  }
  Eigen::MatrixXd F(J, kNumParameters);  // rows f̃_j at reached angles
  Eigen::VectorXd z(J);
  for (int j = 0; j < J; ++j) {
    const PositionMeasurement& m = *measured[points[j].position];
    F.row(j) = Regressor(Q, m.alpha_deg * kDegToRad, m.beta_deg * kDegToRad, points[j].group).transpose();
    z(j) = z_of[points[j].position](points[j].group);
  }
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(n_targets, J);
  Matrix18 A;
  for (int k = 0; k < n_targets; ++k) {
    for (const auto& [j, w] : target_weights[k]) W(k, j) += w;
    A.row(k) = plan.targets[k].target.a.transpose();
  }

  // MODEL.md §6. Compensation across targets (paper (4.2)): Ã = W F̃, and the
  // rows of A Ã⁻¹ W are unbiased estimators of the targets at the reached angles.
  const Matrix18 A_tilde = W * F;
  Eigen::FullPivLU<Matrix18> lu_tilde(A_tilde);
  const bool can_compensate = lu_tilde.isInvertible();
  Eigen::MatrixXd W_comp;
  if (can_compensate) W_comp = A * lu_tilde.inverse() * W;

  Eigen::MatrixXd W_final = Eigen::MatrixXd::Zero(n_targets, J);
  std::vector<std::string> method(n_targets);
  for (int k = 0; k < n_targets; ++k) {
    const auto& tw = target_weights[k];
    const Vector18 bias = (W.row(k) * F).transpose() - A.row(k).transpose();
    if (bias.cwiseAbs().maxCoeff() < 1e-13) {
      W_final.row(k) = W.row(k);
      method[k] = "as-planned";
      continue;
    }
    if (int(tw.size()) == kNumParameters) {
      // A full support: the 18 equations Σ w̃ f̃ = a determine new weights.
      Eigen::MatrixXd Fs(kNumParameters, kNumParameters);
      for (int s = 0; s < kNumParameters; ++s) Fs.col(s) = F.row(tw[s].first).transpose();
      Eigen::FullPivLU<Eigen::MatrixXd> lu(Fs);
      if (lu.isInvertible()) {
        const Eigen::VectorXd w = lu.solve(A.row(k).transpose());
        for (int s = 0; s < kNumParameters; ++s) W_final(k, tw[s].first) = w(s);
        method[k] = "exact-support";
        continue;
      }
    }
    if (!can_compensate) {
      summary.message = "the reached angles make the compensation matrix singular (target " +
                        plan.targets[k].target.name + "); re-measure closer to the plan";
      return result;
    }
    W_final.row(k) = W_comp.row(k);
    method[k] = "compensated";
  }

  // With coarse correction the fine estimators estimate x̄' of the corrected
  // readings; the raw parameters are x̄ = C x̄' + d, so l = (C a)ᵀ x̄' + aᵀd with
  // (C a)ᵀ x̄' estimated through any complete set of targets: (C a)ᵀ A⁻¹ (A x̄').
  Vector18 c = Vector18::Ones(), d = Vector18::Zero();
  if (coarse) CoarseComposition(result.coarse, options.g_model, c, d);
  const Matrix18 A_inv = A.inverse();
  Eigen::MatrixXd W_out(n_targets, J);
  for (int k = 0; k < n_targets; ++k) {
    if (coarse) W_out.row(k) = (c.cwiseProduct(A.row(k).transpose())).transpose() * A_inv * W_final;
    else W_out.row(k) = W_final.row(k);
  }

  // Least squares on all measured (position, group) pairs whose sign is
  // guaranteed at the planned angles (the same admissibility as the plan).
  std::vector<std::pair<int, int>> ls_points;
  for (const auto& [pos, m] : measured) {
    const auto& pp = plan.positions[pos];
    for (int g = 0; g < 3; ++g)
      if (SignMargin(Q, plan.options.bounds, pp.alpha_deg * kDegToRad, pp.beta_deg * kDegToRad, g) > 0)
        ls_points.push_back({pos, g});
  }
  Eigen::MatrixXd F_ls(ls_points.size(), kNumParameters);
  Eigen::VectorXd z_ls(ls_points.size());
  for (size_t r = 0; r < ls_points.size(); ++r) {
    const PositionMeasurement& m = *measured[ls_points[r].first];
    F_ls.row(r) = Regressor(Q, m.alpha_deg * kDegToRad, m.beta_deg * kDegToRad, ls_points[r].second).transpose();
    z_ls(r) = z_of[ls_points[r].first](ls_points[r].second);
  }
  const Matrix18 normal = F_ls.transpose() * F_ls;
  Eigen::LDLT<Matrix18> ldlt(normal);
  const bool ls_ok = ls_points.size() >= size_t(kNumParameters) && ldlt.info() == Eigen::Success &&
                     Eigen::FullPivLU<Matrix18>(normal).rank() == kNumParameters;

  for (int k = 0; k < n_targets; ++k) {
    ParameterEstimate e;
    const Target& t = plan.targets[k].target;
    e.name = t.name;
    e.unit = t.unit;
    e.estimate = W_out.row(k).dot(z) + t.a.dot(d);
    e.guaranteed_error_sigma = W_out.row(k).cwiseAbs().sum();
    if (options.sigma) e.guaranteed_error = e.guaranteed_error_sigma * *options.sigma;
    e.planned_guaranteed_error_sigma = plan.targets[k].guaranteed_error;
    e.recompute_method = method[k];
    e.points = int((W_out.row(k).array().abs() > 1e-12).count());
    if (ls_ok) {
      const Vector18 ca = c.cwiseProduct(t.a);
      const Eigen::VectorXd weights = F_ls * ldlt.solve(ca);
      e.least_squares_estimate = weights.dot(z_ls) + t.a.dot(d);
      e.least_squares_error_sigma = weights.cwiseAbs().sum();
    }
    if (e.planned_guaranteed_error_sigma > 0)
      summary.max_error_change = std::max(summary.max_error_change,
          std::abs(e.guaranteed_error_sigma - e.planned_guaranteed_error_sigma) / e.planned_guaranteed_error_sigma);
    result.parameters.push_back(std::move(e));
  }
  summary.targets = n_targets;
  summary.ok = true;
  if (!ls_ok) summary.message = "least-squares comparison unavailable (fewer than 18 independent measurements)";
  if (coarse) summary.message += (summary.message.empty() ? "" : "; ") + result.coarse.message;
  return result;
}

std::vector<double> DeletionResiduals(const std::vector<Eigen::Matrix<double, 3, kNumParameters>>& F,
                                      const std::vector<Eigen::Vector3d>& z) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> out(F.size(), nan);
  if (F.size() != z.size() || F.empty()) return out;
  Matrix18 normal = Matrix18::Zero();
  Vector18 rhs = Vector18::Zero();
  for (size_t k = 0; k < F.size(); ++k) {
    normal += F[k].transpose() * F[k];
    rhs += F[k].transpose() * z[k];
  }
  const Eigen::FullPivLU<Matrix18> lu(normal);
  if (!lu.isInvertible()) return out;
  const Matrix18 M = lu.inverse();
  const Vector18 x = lu.solve(rhs);
  for (size_t k = 0; k < F.size(); ++k) {
    const Eigen::Vector3d r = z[k] - F[k] * x;
    const Eigen::Matrix3d I_minus_H = Eigen::Matrix3d::Identity() - F[k] * M * F[k].transpose();
    // A leverage of 1 in some direction: the other positions say nothing there.
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(I_minus_H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    if (!(svd.singularValues()(2) > 1e-9)) continue;
    out[k] = svd.solve(r).cwiseAbs().maxCoeff();
  }
  return out;
}

}  // namespace standcal::estimator
