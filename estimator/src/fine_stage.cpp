// The fine stage on the exact model (fine_stage.hpp).
#include "fine_stage.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace standcal::estimator::internal {

FineLinearisation Linearise(const FineProblem& problem, const Vector18& t0) {
  FineLinearisation lin;
  lin.t0 = t0;
  const int J = int(problem.points.size());
  lin.jacobian_x.resize(J, kNumParameters);
  lin.residual.resize(J);
  std::map<int, ExactMeasurementModel::Evaluation> at;  // one evaluation per position
  for (int j = 0; j < J; ++j) {
    const FinePoint& pt = problem.points[j];
    const FineMeasured& m = problem.measured.at(pt.position);
    // Each row uses the sign its estimator was planned with (verified later
    // to be the input's sign for every parameter vector in the box).
    std::array<bool, 3> positive{};
    const Eigen::Vector3d M = problem.model->Q() * NominalForce(m.alpha, m.beta);
    for (int p = 0; p < 3; ++p) positive[p] = M(p) >= 0;
    positive[pt.group] = pt.positive;
    const auto e = problem.model->Evaluate(t0, m.alpha, m.beta, positive);
    lin.jacobian_x.row(j) = e.jacobian.row(pt.group) * problem.A;
    lin.residual(j) = m.z(pt.group) - e.z(pt.group);
  }
  return lin;
}

FineWeights RecomputeWeights(const FineProblem& problem, const Eigen::MatrixXd& F) {
  FineWeights out;
  const int n = int(problem.planned_weights.rows());
  const int J = int(problem.points.size());
  const Eigen::MatrixXd& W = problem.planned_weights;
  const Matrix18& A = problem.A;
  // Compensation across targets (paper (4.2)): Ã = W F, and the rows of
  // A Ã⁻¹ W are unbiased estimators of the targets.
  const Matrix18 A_tilde = W * F;
  Eigen::FullPivLU<Matrix18> lu_tilde(A_tilde);
  const bool can_compensate = lu_tilde.isInvertible();
  Eigen::MatrixXd W_comp;
  if (can_compensate) W_comp = A * lu_tilde.inverse() * W;
  out.W = Eigen::MatrixXd::Zero(n, J);
  out.method.assign(n, "");
  for (int k = 0; k < n; ++k) {
    const Vector18 bias = (W.row(k) * F).transpose() - A.row(k).transpose();
    if (bias.cwiseAbs().maxCoeff() < 1e-13) {
      out.W.row(k) = W.row(k);
      out.method[k] = "as-planned";
      continue;
    }
    if (problem.support_size[k] == kNumParameters) {
      // A full support: the 18 equations Σ w̃ f̃ = a determine new weights.
      std::vector<int> cols;
      for (int j = 0; j < J; ++j)
        if (W(k, j) != 0) cols.push_back(j);
      if (int(cols.size()) == kNumParameters) {
        Eigen::MatrixXd Fs(kNumParameters, kNumParameters);
        for (int s = 0; s < kNumParameters; ++s) Fs.col(s) = F.row(cols[s]).transpose();
        Eigen::FullPivLU<Eigen::MatrixXd> lu(Fs);
        if (lu.isInvertible()) {
          const Eigen::VectorXd w = lu.solve(A.row(k).transpose());
          for (int s = 0; s < kNumParameters; ++s) out.W(k, cols[s]) = w(s);
          out.method[k] = "exact-support";
          continue;
        }
      }
    }
    if (!can_compensate) {
      out.message = "the reached angles make the compensation matrix singular (target " + std::to_string(k + 1) +
                    "); re-measure closer to the plan";
      return out;
    }
    out.W.row(k) = W_comp.row(k);
    out.method[k] = "compensated";
  }
  out.ok = true;
  return out;
}

FineResult RunFineStage(const FineProblem& problem, const Vector18& start, double sigma,
                        const FineStageOptions& options) {
  FineResult out;
  Vector18 t = start;
  for (int it = 1; it <= options.max_iterations; ++it) {
    FineLinearisation lin = Linearise(problem, t);
    FineWeights weights = RecomputeWeights(problem, lin.jacobian_x);
    if (!weights.ok) {
      out.message = weights.message;
      return out;
    }
    const Vector18 update = weights.W * lin.residual;
    if (!update.allFinite()) {
      out.message = "the fine stage diverged (a non-finite update at iteration " + std::to_string(it) + ")";
      return out;
    }
    double smallest = 1e-9;
    if (sigma > 0) {
      smallest = std::numeric_limits<double>::infinity();
      for (int k = 0; k < weights.W.rows(); ++k)
        smallest = std::min(smallest, sigma * weights.W.row(k).cwiseAbs().sum());
    }
    const double ratio = update.cwiseAbs().maxCoeff() / smallest;
    out.report.iterations = it;
    out.report.last_update_ratio = ratio;
    out.estimate = t + update;
    out.last = std::move(lin);
    out.weights = std::move(weights);
    out.last_update = update;
    if (ratio < options.update_tolerance) {
      out.report.converged = true;
      out.ok = true;
      return out;
    }
    t = out.estimate;
  }
  out.message = fmt::format(
      "the fine stage did not converge in {} iterations (last update {:.3g} of the smallest guaranteed "
      "error); the data do not fit the model",
      options.max_iterations, out.report.last_update_ratio);
  return out;
}

GuaranteedErrors ComputeGuaranteedErrors(const FineProblem& problem, const FineResult& fine, double sigma,
                                         const Vector18& prior) {
  GuaranteedErrors g;
  const Eigen::MatrixXd& W = fine.weights.W;
  const int n = int(W.rows());
  const int J = int(W.cols());
  for (int k = 0; k < n; ++k) g.noise(k) = sigma * W.row(k).cwiseAbs().sum();
  const Vector18 offset = fine.last_update.cwiseAbs();  // |t̂ − t0|
  const Vector18& t0 = fine.last.t0;
  // The a-priori box about t0. Entries without a bound are never read by the
  // remainder bound (biases) — keep them finite for the arithmetic.
  Vector18 box;
  for (int k = 0; k < n; ++k) box(k) = std::isfinite(prior(k)) ? prior(k) + std::abs(t0(k)) : 1.0;
  Eigen::VectorXd remainder(J);
  auto bound_over = [&](const Vector18& b) {
    for (int j = 0; j < J; ++j) {
      const FinePoint& pt = problem.points[j];
      remainder(j) = problem.model->RemainderBound(t0, b, pt.group, pt.positive);
    }
    Vector18 r;
    for (int k = 0; k < n; ++k) r(k) = W.row(k).cwiseAbs().dot(remainder);
    return r;
  };
  for (g.rounds = 1; g.rounds <= 200; ++g.rounds) {
    g.remainder = bound_over(box);
    g.total = g.noise + g.remainder;
    Vector18 next = box;
    for (int k = 0; k < n; ++k) next(k) = std::min(box(k), g.total(k) + offset(k));
    const double shrink = ((box - next).array() / box.array().max(1e-300)).maxCoeff();
    box = next;
    if (shrink < 1e-9) break;
  }
  // The last remainder was bounded over `box` (which holds the truth), so
  // g.total is rigorous; established when the curvature term is small.
  g.box = box;
  g.remainder_max = J > 0 ? remainder.maxCoeff() : 0.0;
  g.established = true;
  for (int k = 0; k < n; ++k)
    if (!(g.remainder(k) <= g.noise(k))) g.established = false;
  if (!g.established) {
    int worst = 0;
    for (int k = 0; k < n; ++k)
      if (g.remainder(k) / g.noise(k) > g.remainder(worst) / g.noise(worst)) worst = k;
    g.message = fmt::format(
        "the linearisation remainder could not be bounded below the noise bound (target {}: remainder "
        "{:.3g} against {:.3g}): the a-priori bounds (bounds.*) are too wide for the model's curvature",
        worst + 1, g.remainder(worst), g.noise(worst));
  }
  return g;
}

}  // namespace standcal::estimator::internal
