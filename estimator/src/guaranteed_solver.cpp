#include "standcal/estimator/guaranteed_solver.hpp"

#include <fmt/format.h>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "solvers.hpp"

namespace standcal::estimator {

const char* ToString(SolverKind k) {
  switch (k) {
    case SolverKind::kClp:
      return "clp";
    case SolverKind::kIpopt:
      return "ipopt";
    default:
      return "fast";
  }
}

const char* ToString(SolveStatus s) {
  switch (s) {
    case SolveStatus::kOptimal:
      return "optimal";
    case SolveStatus::kInfeasible:
      return "infeasible";
    default:
      return "failed";
  }
}

Status SolverOptions::Validate() const {
  if (!(support_threshold > 0) || support_threshold > 1e-3)
    return InvalidArgument("solver.support_threshold must be in (0, 1e-3]");
  if (!(ipopt_tolerance > 0) || ipopt_tolerance > 1e-4)
    return InvalidArgument("solver.ipopt_tolerance must be in (0, 1e-4]");
  if (ipopt_max_iterations < 1) return InvalidArgument("solver.ipopt_max_iterations must be >= 1");
  if (!(optimality_tolerance > 0) || optimality_tolerance > 1e-3)
    return InvalidArgument("solver.optimality_tolerance must be in (0, 1e-3]");
  if (!(fast_pricing_tolerance > 0) || fast_pricing_tolerance > 1e-6)
    return InvalidArgument("solver.fast_pricing_tolerance must be in (0, 1e-6]");
  return OkStatus();
}

std::string TargetSolution::BriefReport() const {
  return fmt::format("{}: {}, guaranteed error {:.6f} sigma, {} points, residual {:.1e}, gap {:.1e}, {:.3f} s",
                     target.name, ToString(status), guaranteed_error, weights.size(), max_residual, optimality_gap,
                     seconds);
}

Vector18 UnbiasednessResidual(const Eigen::Matrix3d& Q, const std::vector<WeightedPoint>& weights, const Vector18& a) {
  Vector18 sum = Vector18::Zero();
  for (const auto& w : weights)
    sum += w.weight * Regressor(Q, w.alpha_deg * kDegToRad, w.beta_deg * kDegToRad, w.group);
  return sum - a;
}

std::unique_ptr<GuaranteedSolver> MakeSolver(const SolverOptions& options) {
  if (options.kind == SolverKind::kIpopt) return MakeIpoptSolver(options);
  if (options.kind == SolverKind::kFast) return MakeFastSolver(options);
  return MakeClpSolver(options);
}

std::vector<TargetSolution> GuaranteedSolver::SolveGrid(const Grid& grid, const Eigen::Matrix3d& Q,
                                                        const SignBounds& bounds, const std::vector<Target>& targets,
                                                        GridSolveInfo& info) {
  const auto t0 = std::chrono::steady_clock::now();
  const AdmissibleSet set = BuildAdmissibleSet(grid, Q, bounds);
  info.admissible_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  info.candidates = long(set.candidates.size());
  info.per_group = set.per_group;
  for (int p = 0; p < 3; ++p)
    if (set.per_group[p] == 0) return {};
  return SolveAll(set, targets);
}

namespace internal {

void FinishSolution(const AdmissibleSet& set, const std::vector<double>& candidate_weights,
                    const SolverOptions& options, TargetSolution& solution) {
  std::vector<size_t> support;
  for (size_t j = 0; j < candidate_weights.size(); ++j)
    if (std::abs(candidate_weights[j]) > options.support_threshold) support.push_back(j);

  std::vector<double> w(support.size());
  for (size_t s = 0; s < support.size(); ++s) w[s] = candidate_weights[support[s]];

  // Polishing: on a basic support (≤ 18 independent regressors) the equations
  // F_S w_S = a determine w_S exactly; solving them in double precision
  // removes the LP's feasibility tolerance (~1e-7) from the weights.
  if (options.polish && !support.empty() && support.size() <= size_t(kNumParameters)) {
    Eigen::MatrixXd F(kNumParameters, support.size());
    for (size_t s = 0; s < support.size(); ++s) F.col(s) = set.RegressorOf(set.candidates[support[s]]);
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(F);
    if (qr.rank() == Eigen::Index(support.size())) {
      Eigen::VectorXd polished = qr.solve(solution.target.a);
      const double res = (F * polished - solution.target.a).cwiseAbs().maxCoeff();
      if (res < 1e-10)
        for (size_t s = 0; s < support.size(); ++s) w[s] = polished(s);
    }
  }

  solution.weights.clear();
  solution.guaranteed_error = 0;
  for (size_t s = 0; s < support.size(); ++s) {
    const Candidate& c = set.candidates[support[s]];
    solution.weights.push_back({set.AlphaDeg(c), set.BetaDeg(c), c.group, w[s]});
    solution.guaranteed_error += std::abs(w[s]);
  }
  solution.max_residual = UnbiasednessResidual(set.Q, solution.weights, solution.target.a).cwiseAbs().maxCoeff();
}

bool CertifyOptimality(const AdmissibleSet& set, const Vector18& lambda, const SolverOptions& options,
                       TargetSolution& solution) {
  double max_dot = 0;
  for (const auto& c : set.candidates) max_dot = std::max(max_dot, std::abs(set.RegressorOf(c).dot(lambda)));
  solution.lower_bound = max_dot > 0 ? solution.target.a.dot(lambda) / max_dot : 0.0;
  solution.optimality_gap = solution.guaranteed_error > 0
                                ? (solution.guaranteed_error - solution.lower_bound) / solution.guaranteed_error
                                : 0.0;
  return solution.optimality_gap <= options.optimality_tolerance;
}

}  // namespace internal
}  // namespace standcal::estimator
