// From averaged readings to estimates with guaranteed bounds (estimates.hpp;
// method in docs/estimator.md §Estimates from measurements).
#include "standcal/estimator/estimates.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include "fine_stage.hpp"
#include "standcal/estimator/aposteriori_bounds.hpp"
#include "standcal/estimator/consistency_test.hpp"
#include "standcal/estimator/measurement_model.hpp"
#include "standcal/estimator/predicted_errors.hpp"

namespace standcal::estimator {

Eigen::Vector3d MeasurementZ(const Eigen::Vector3d& mean_reading, double g_model, const Eigen::Matrix3d& Q,
                             double alpha_deg, double beta_deg) {
  const Eigen::Vector3d M = Q * NominalForce(alpha_deg * kDegToRad, beta_deg * kDegToRad);
  return (mean_reading - g_model * M) / g_model;
}

Status CoarseOptions::Validate() const {
  if (!(scale_threshold > 0) || scale_threshold > 0.5)
    return InvalidArgument("coarse.scale_threshold must be in (0, 0.5]");
  return OkStatus();
}

Status EnvelopeBounds::Validate() const {
  if (!(scale_max > 0 && scale_max <= 0.2)) return InvalidArgument("bounds.scale_max must be in (0, 0.2]");
  if (!(misalignment_max > 0 && misalignment_max <= 0.2))
    return InvalidArgument("bounds.misalignment_max must be in (0, 0.2] rad");
  if (!(bias_max > 0 && bias_max <= 0.5))
    return InvalidArgument("bounds.bias_max must be in (0, 0.5] (fractions of g)");
  return OkStatus();
}

Status FineStageOptions::Validate() const {
  if (max_iterations < 1 || max_iterations > 1000) return InvalidArgument("fine.max_iterations must be in [1, 1000]");
  if (!(update_tolerance > 0 && update_tolerance <= 0.5))
    return InvalidArgument("fine.update_tolerance must be in (0, 0.5]");
  return OkStatus();
}

Status EstimationOptions::Validate() const {
  if (!(g_model > 0)) return InvalidArgument("g_model must be > 0");
  if (sigma && !(*sigma > 0)) return InvalidArgument("sigma must be > 0");
  if (Status s = fine.Validate(); !s) return s;
  return coarse.Validate();
}

Eigen::Vector3d CoarseCalibration::Correct(const Eigen::Vector3d& reading) const {
  return (reading - bias).cwiseQuotient(scale);
}

std::string EstimationSummary::BriefReport() const {
  return fmt::format(
      "{}: {} targets from {} positions; coarse calibration {}; "
      "max change of guaranteed error at reached angles {:.3g}%{}{}",
      ok ? "OK" : "FAILED", targets, positions_used, coarse_applied ? "applied" : "not needed", 100 * max_error_change,
      message.empty() ? "" : "; ", message);
}

std::string EstimationResult::Problem() const {
  if (!summary.ok) return summary.message.empty() ? "the estimates could not be computed" : summary.message;
  std::string out;
  for (const auto& v : violations) out += (out.empty() ? "" : "; ") + v;
  if (consistency.checked && !consistency.consistent) {
    out += (out.empty() ? "" : "; ") +
           fmt::format(
               "the measurements are inconsistent with sigma: the smallest sigma any parameter vector fits is "
               "{:.3g}, {:.2f} times the configured sigma ({} measurements) — an error the position checks did not "
               "catch (a slow warm-up or drift, an offset that changed between positions, a faulty channel); "
               "the estimates and their bounds are not trustworthy",
               consistency.sigma_min, consistency.ratio, consistency.measurements);
  } else if (!consistency.checked) {
    out += (out.empty() ? "" : "; ") + std::string("consistency not tested: ") + consistency.message;
  }
  return out;
}

namespace {

using internal::FineMeasured;
using internal::FinePoint;
using internal::FineProblem;

std::string Fmt(double v) { return fmt::format("{:.3g}", v); }

// Deletion residuals on blocks of rows (one block per position): see
// DeletionResiduals below.
std::vector<double> BlockDeletionResiduals(const std::vector<Eigen::MatrixXd>& F,
                                           const std::vector<Eigen::VectorXd>& z) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> out(F.size(), nan);
  if (F.size() != z.size() || F.empty()) return out;
  Matrix18 normal = Matrix18::Zero();
  Vector18 rhs = Vector18::Zero();
  for (size_t k = 0; k < F.size(); ++k) {
    if (F[k].rows() == 0) continue;
    normal += F[k].transpose() * F[k];
    rhs += F[k].transpose() * z[k];
  }
  const Eigen::FullPivLU<Matrix18> lu(normal);
  if (!lu.isInvertible()) return out;
  const Matrix18 M = lu.inverse();
  const Vector18 x = lu.solve(rhs);
  for (size_t k = 0; k < F.size(); ++k) {
    if (F[k].rows() == 0) continue;
    const Eigen::VectorXd r = z[k] - F[k] * x;
    const Eigen::MatrixXd I_minus_H = Eigen::MatrixXd::Identity(F[k].rows(), F[k].rows()) - F[k] * M * F[k].transpose();
    // A leverage of 1 in some direction: the other positions say nothing there.
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(I_minus_H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    if (!(svd.singularValues().minCoeff() > 1e-9)) continue;
    out[k] = svd.solve(r).cwiseAbs().maxCoeff();
  }
  return out;
}

}  // namespace

EstimationResult EstimateFromMeasurements(const Plan& plan, const std::vector<PositionMeasurement>& positions,
                                          const EstimationOptions& options) {
  EstimationResult result;
  EstimationSummary& summary = result.summary;
  if (Status s = options.Validate(); !s) {
    summary.message = s.error().message;
    return result;
  }
  const Eigen::Matrix3d& Q = plan.options.Q;
  const int n_targets = int(plan.targets.size());
  if (n_targets != kNumParameters) {
    summary.message = "the plan has " + std::to_string(n_targets) + " targets; all 18 are needed";
    return result;
  }
  const ExactMeasurementModel model(plan.options.convention, Q);
  // The model's parameters are the convention's targets in Targets() order;
  // map the plan's targets onto them by name.
  const std::vector<Target> canonical = Targets(plan.options.convention);
  std::vector<int> to_canonical(n_targets, -1);
  for (int k = 0; k < n_targets; ++k)
    for (int c = 0; c < kNumParameters; ++c)
      if (canonical[c].name == plan.targets[k].target.name &&
          (canonical[c].a - plan.targets[k].target.a).cwiseAbs().maxCoeff() < 1e-12)
        to_canonical[k] = c;
  for (int k = 0; k < n_targets; ++k)
    if (to_canonical[k] < 0) {
      summary.message = "plan target '" + plan.targets[k].target.name + "' is not one of convention " +
                        ToString(plan.options.convention) + "'s 18 targets";
      return result;
    }

  // Measurements by plan position.
  std::map<int, const PositionMeasurement*> measured;
  for (const auto& m : positions) {
    if (m.plan_index < 0 || m.plan_index >= int(plan.positions.size())) {
      summary.message =
          "measurement for plan position " + std::to_string(m.plan_index) + " which the plan does not have";
      return result;
    }
    if (!m.mean_reading.allFinite() || !std::isfinite(m.alpha_deg) || !std::isfinite(m.beta_deg)) {
      summary.message = "measurement of plan position " + std::to_string(m.plan_index + 1) + " is not finite";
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

  // The estimators' points and planned weights (rows in the model's order).
  FineProblem problem;
  problem.model = &model;
  std::map<std::pair<int, int>, int> point_index;
  std::vector<std::vector<std::pair<int, double>>> target_weights(kNumParameters);
  for (int k = 0; k < n_targets; ++k) {
    const int c = to_canonical[k];
    for (const auto& w : plan.targets[k].weights) {
      const int pos = position_of(w.alpha_deg, w.beta_deg);
      if (pos < 0 || !measured.count(pos)) {
        summary.message = fmt::format("position alpha {:.6g}°, beta {:.6g}° (used by {}) was not measured", w.alpha_deg,
                                      w.beta_deg, plan.targets[k].target.name);
        return result;
      }
      auto [it, inserted] = point_index.try_emplace({pos, w.group}, int(problem.points.size()));
      if (inserted) {
        const auto& pp = plan.positions[pos];
        const Eigen::Vector3d M = Q * NominalForce(pp.alpha_deg * kDegToRad, pp.beta_deg * kDegToRad);
        problem.points.push_back({pos, w.group, M(w.group) >= 0});
      }
      target_weights[c].push_back({it->second, w.weight});
    }
  }
  const int J = int(problem.points.size());
  summary.positions_used = int(measured.size());
  problem.planned_weights = Eigen::MatrixXd::Zero(kNumParameters, J);
  problem.support_size.assign(kNumParameters, 0);
  for (int c = 0; c < kNumParameters; ++c) {
    for (const auto& [j, w] : target_weights[c]) problem.planned_weights(c, j) += w;
    problem.support_size[c] = int(target_weights[c].size());
    problem.A.row(c) = canonical[c].a.transpose();
  }
  for (const auto& [pos, m] : measured)
    problem.measured[pos] = {m->alpha_deg * kDegToRad, m->beta_deg * kDegToRad,
                             MeasurementZ(m->mean_reading, options.g_model, Q, m->alpha_deg, m->beta_deg)};

  // 1. The coarse stage (MODEL.md §7.3): the fine stage's starting point.
  const CanonicalIndex& ix = CanonicalIndices();
  Vector18 start = Vector18::Zero();
  if (options.coarse.enabled) {
    result.coarse = FitCoarseCalibration(positions, options.g_model, options.coarse);
    summary.coarse_applied = result.coarse.fitted && result.coarse.needed;
    if (result.coarse.fitted) {
      for (int p = 0; p < 3; ++p) {
        const double scale_error = result.coarse.scale(p) - 1;
        if (std::abs(scale_error) > plan.options.envelope.scale_max) {
          result.violations.push_back("the coarse stage finds a scale error of " + Fmt(scale_error) +
                                      " on accelerometer " + std::to_string(p + 1) + ", outside bounds.scale_max " +
                                      Fmt(plan.options.envelope.scale_max) +
                                      " (the envelope the guarantee is established for)");
        }
        start(ix.scale_plus[p]) = start(ix.scale_minus[p]) = scale_error;
        start(ix.w[p]) = result.coarse.bias(p) / options.g_model;
      }
      if (result.coarse.outlier >= 0) {
        const PositionMeasurement& m = positions[result.coarse.outlier];
        result.coarse_outlier_position = m.plan_index;
        result.violations.push_back("position " + std::to_string(m.plan_index + 1) +
                                    " is an outlier of the coarse fit (|f|/g_model − 1 = " +
                                    Fmt(result.coarse.outlier_residual) + " against the others' spread)");
      }
    }
  }

  // 2. The fine stage on the exact model.
  const double sigma = options.sigma.value_or(0.0);
  internal::FineResult fine = internal::RunFineStage(problem, start, sigma, options.fine);
  result.fine = fine.report;
  if (!fine.ok) {
    summary.message = fine.message;
    return result;
  }
  const Vector18 t_hat = fine.estimate;
  const Vector18& t0 = fine.last.t0;

  // 3. Guaranteed errors with the remainder of the final linearisation.
  internal::GuaranteedErrors errors;
  if (options.sigma) {
    errors = internal::ComputeGuaranteedErrors(problem, fine, sigma, PriorHalfWidths(plan.options));
    result.fine.remainder_max = errors.remainder_max;
    result.fine.remainder_max_sigma = errors.remainder_max / sigma;
    if (!errors.established) result.violations.push_back(errors.message);
  }

  // 4. Every measured (position, group): its input sign, certain over the box?
  //    The estimators' own points must have the sign their plan assumed.
  const double D = options.sigma ? ExactMeasurementModel::InputDeviationBound(errors.box) : 0.0;
  LinearizedData data;
  data.t0 = t0;
  std::vector<Eigen::MatrixXd> block_F;
  std::vector<Eigen::VectorXd> block_z;
  std::vector<int> block_position;
  std::vector<std::pair<int, int>> ls_rows;  // (data row, a-priori admissible) for least squares
  for (const auto& [pos, m] : problem.measured) {
    const auto e0 = model.Evaluate(t0, m.alpha, m.beta);
    const auto e_hat = model.Evaluate(t_hat, m.alpha, m.beta);
    PositionResidual pr;
    pr.plan_index = pos;
    std::vector<int> rows;
    for (int p = 0; p < 3; ++p) {
      const bool certain = std::abs(e0.input(p)) > D + 1e-12;
      const bool used = point_index.count({pos, p}) > 0;
      if (used) {
        const FinePoint& pt = problem.points[point_index[{pos, p}]];
        if (!certain || (e0.input(p) > 0) != pt.positive) {
          result.violations.push_back(
              fmt::format("the sign of accelerometer {}'s input at position {} is not the one the plan assumed for "
                          "every parameter vector within the guaranteed errors (input {:.3g}, uncertainty {:.3g}): the "
                          "a-priori bounds (bounds.v_max, bounds.u_max) do not hold for this stand and block",
                          p + 1, pos + 1, e0.input(p), D));
        }
      }
      if (!certain) continue;
      pr.residual(p) = m.z(p) - e_hat.z(p);
      LinearizedRow row;
      row.position = pos;
      row.group = p;
      row.residual = m.z(p) - e0.z(p);
      row.jacobian = e0.jacobian.row(p).transpose();
      if (options.sigma) row.remainder = model.RemainderBound(t0, errors.box, p, e0.input(p) > 0);
      const auto& pp = plan.positions[pos];
      const bool admissible =
          SignMargin(Q, plan.options.bounds, pp.alpha_deg * kDegToRad, pp.beta_deg * kDegToRad, p) > 0;
      if (admissible) ls_rows.push_back({int(data.rows.size()), 1});
      rows.push_back(int(data.rows.size()));
      data.rows.push_back(row);
    }
    Eigen::MatrixXd Fk(rows.size(), kNumParameters);
    Eigen::VectorXd zk(rows.size());
    for (size_t r = 0; r < rows.size(); ++r) {
      Fk.row(r) = data.rows[rows[r]].jacobian.transpose();
      zk(r) = data.rows[rows[r]].residual;
    }
    block_F.push_back(Fk);
    block_z.push_back(zk);
    block_position.push_back(pos);
    result.residuals.push_back(pr);
  }
  if (options.sigma) {
    const std::vector<double> deletion = BlockDeletionResiduals(block_F, block_z);
    for (size_t k = 0; k < deletion.size(); ++k) result.residuals[k].deletion_residual_sigma = deletion[k] / sigma;
  }

  // 5. The exact consistency test and the a-posteriori intervals.
  ConsistencyTest& consistency = result.consistency;
  std::optional<AposterioriBox> box;
  if (options.sigma) {
    consistency.measurements = int(data.rows.size());
    for (const auto& row : data.rows) consistency.remainder_max = std::max(consistency.remainder_max, row.remainder);
    const ChebyshevFit cheb = FitChebyshev(data, sigma);
    if (cheb.solved) {
      consistency.checked = true;
      consistency.sigma_min = cheb.sigma_min;
      consistency.sigma_min_lower = cheb.sigma_min_lower;
      consistency.ratio = cheb.sigma_min / sigma;
      consistency.consistent = cheb.sigma_min <= sigma + consistency.remainder_max;
      for (int r : cheb.active_rows) {
        const int pos = data.rows[r].position;
        if (std::find(consistency.active_positions.begin(), consistency.active_positions.end(), pos) ==
            consistency.active_positions.end())
          consistency.active_positions.push_back(pos);
      }
    } else {
      consistency.message = cheb.message;
    }
    box = ComputeAposterioriBox(data, sigma, errors.box);
    if (!box->feasible) {
      if (consistency.consistent) {
        // Feasible in the Chebyshev LP (no box) but not inside the a-priori
        // box: the data put the parameters outside their guaranteed errors.
        consistency.consistent = false;
        consistency.message = box->message;
      }
      box.reset();
    }
  } else {
    consistency.message = "no sigma configured";
  }

  // 6. The a-priori bounds and the envelope, against the estimates: an
  //    interval wholly outside its bound contradicts the assumption.
  if (options.sigma) {
    const Vector18 prior = PriorHalfWidths(plan.options);
    for (int c = 0; c < kNumParameters; ++c) {
      if (!std::isfinite(prior(c))) continue;
      const double lowest = std::abs(t_hat(c)) - errors.total(c);
      if (lowest > prior(c) * (1 + 1e-9) + 1e-15)
        result.violations.push_back("the data put " + canonical[c].name + " at " + Fmt(t_hat(c)) + " ± " +
                                    Fmt(errors.total(c)) + ", outside its a-priori bound " + Fmt(prior(c)) +
                                    " (bounds.*): the plan's admissible positions assumed it");
    }
    for (int p = 0; p < 3; ++p) {
      const double lowest = std::abs(t_hat(ix.w[p])) - errors.total(ix.w[p]);
      if (lowest > plan.options.envelope.bias_max)
        result.violations.push_back("the bias of accelerometer " + std::to_string(p + 1) + " is " +
                                    Fmt(t_hat(ix.w[p])) + " g_model, outside bounds.bias_max " +
                                    Fmt(plan.options.envelope.bias_max));
    }
  }

  // 7. Least squares on the a-priori admissible rows (comparison only).
  Eigen::MatrixXd F_ls(ls_rows.size(), kNumParameters);
  Eigen::VectorXd z_ls(ls_rows.size());
  for (size_t r = 0; r < ls_rows.size(); ++r) {
    F_ls.row(r) = data.rows[ls_rows[r].first].jacobian.transpose();
    z_ls(r) = data.rows[ls_rows[r].first].residual;
  }
  const Matrix18 normal = F_ls.transpose() * F_ls;
  Eigen::LDLT<Matrix18> ldlt(normal);
  const bool ls_ok = ls_rows.size() >= size_t(kNumParameters) && ldlt.info() == Eigen::Success &&
                     Eigen::FullPivLU<Matrix18>(normal).rank() == kNumParameters;

  // 8. The parameters, in the plan's order.
  const Eigen::MatrixXd& W = fine.weights.W;
  for (int k = 0; k < n_targets; ++k) {
    const int c = to_canonical[k];
    ParameterEstimate e;
    const Target& t = plan.targets[k].target;
    e.name = t.name;
    e.unit = t.unit;
    e.estimate = t_hat(c);
    e.guaranteed_error_sigma = W.row(c).cwiseAbs().sum();
    if (options.sigma) {
      e.remainder_error = errors.remainder(c);
      e.guaranteed_error = errors.total(c);
    }
    e.planned_guaranteed_error_sigma = plan.targets[k].guaranteed_error;
    e.recompute_method = fine.weights.method[c];
    e.points = int((W.row(c).array().abs() > 1e-12).count());
    if (ls_ok) {
      Vector18 unit = Vector18::Zero();
      unit(c) = 1.0;
      const Eigen::VectorXd weights = F_ls * ldlt.solve(unit);
      e.least_squares_estimate = t0(c) + weights.dot(z_ls);
      e.least_squares_error_sigma = weights.cwiseAbs().sum();
    }
    if (box) e.a_posteriori = AposterioriInterval{box->centre()(c), box->half_width()(c)};
    if (e.planned_guaranteed_error_sigma > 0)
      summary.max_error_change =
          std::max(summary.max_error_change, std::abs(e.guaranteed_error_sigma - e.planned_guaranteed_error_sigma) /
                                                 e.planned_guaranteed_error_sigma);
    result.parameters.push_back(std::move(e));
  }
  summary.targets = n_targets;
  summary.ok = true;
  if (!ls_ok) summary.message = "least-squares comparison unavailable (fewer than 18 independent measurements)";
  if (result.coarse.fitted && summary.coarse_applied)
    summary.message += (summary.message.empty() ? "" : "; ") + result.coarse.message;
  return result;
}

std::vector<double> DeletionResiduals(const std::vector<Eigen::Matrix<double, 3, kNumParameters>>& F,
                                      const std::vector<Eigen::Vector3d>& z) {
  std::vector<Eigen::MatrixXd> blocks(F.begin(), F.end());
  std::vector<Eigen::VectorXd> values(z.begin(), z.end());
  return BlockDeletionResiduals(blocks, values);
}

}  // namespace standcal::estimator
