#pragma once
// Optimal guaranteed estimators (MODEL.md §5): for a target l = aᵀx̄, the
// weights w over the admissible candidates that minimise Σ|w| subject to the
// unbiasedness equations Σ w f̄ = a. The guaranteed (worst-case) error of the
// estimator over all |ρ| ≤ σ is σ·Σ|w|.
#include <memory>
#include <string>
#include <vector>

#include "standcal/common/result.hpp"
#include "standcal/estimator/admissible.hpp"
#include "standcal/estimator/model.hpp"

namespace standcal::estimator {

enum class SolverKind {
  kClp,    // COIN-OR Clp dual simplex on the full LP: the reference path
  kIpopt,  // Ipopt interior point on the same LP: the independent cross-check
  // Column generation on the primal (constraint generation on the 18-variable
  // dual): a small dense simplex on a shared candidate pool, priced by
  // streaming passes over the grid; the last pass is the optimality
  // certificate. Never stores the candidate set (fast_solver.cpp).
  kFast,
};
const char* ToString(SolverKind k);

struct SolverOptions {
  SolverKind kind = SolverKind::kFast;
  // A weight whose magnitude is below this is not part of the support.
  double support_threshold = 1e-9;
  // Recompute the support's weights from the 18 equations in double precision
  // (a QR solve), so Σ w f̄ = a holds to ~1e-14 rather than the LP tolerance.
  bool polish = true;
  // Clp: start each target from the previous target's optimal basis (only the
  // right-hand side changes, so it stays dual feasible). Measured on the paper
  // grid it is 2–30× slower than a fresh start (long degenerate dual pivoting),
  // so it is off by default.
  bool clp_warm_start = false;
  // Ipopt's convergence tolerance (its `tol`).
  double ipopt_tolerance = 1e-10;
  int ipopt_max_iterations = 3000;
  // Relative gap between Σ|w| and the dual certificate accepted as optimal.
  double optimality_tolerance = 1e-9;
  // Fast solver: a candidate improves the restricted LP when |f̄ᵀλ| exceeds
  // 1 + this; the solve ends when no candidate of the grid does.
  double fast_pricing_tolerance = 1e-12;
  [[nodiscard]] Status Validate() const;
};

enum class SolveStatus { kOptimal, kInfeasible, kFailed };
const char* ToString(SolveStatus s);

struct WeightedPoint {
  double alpha_deg = 0;
  double beta_deg = 0;
  int group = 0;  // 0-based
  double weight = 0;
};

// One target's optimal estimator: the Ceres-style summary of its solve.
struct TargetSolution {
  Target target;
  SolveStatus status = SolveStatus::kFailed;
  std::string message;
  double guaranteed_error = 0;  // Σ|w|, units of σ
  double lp_objective = 0;      // the solver's own optimal value
  double max_residual = 0;      // max_i |(Σ w f̄ − a)_i|
  // A certified lower bound on the optimum from the solver's dual λ (weak
  // duality: aᵀλ / max_j |f̄_jᵀλ| ≤ Σ|w| for every unbiased w), and the
  // relative gap of guaranteed_error above it. An "optimal" status is only
  // given when the gap is below SolverOptions::optimality_tolerance.
  double lower_bound = 0;
  double optimality_gap = 0;
  double seconds = 0;
  int iterations = 0;
  std::vector<WeightedPoint> weights;  // the support, ≤ 18 points for a basic solution
  // The dual vector λ the lower bound was computed from (zero when none).
  Vector18 dual = Vector18::Zero();
  std::string BriefReport() const;
};

// What SolveGrid found about the admissible candidates of a grid.
struct GridSolveInfo {
  long candidates = 0;
  std::array<long, 3> per_group{0, 0, 0};
  double admissible_seconds = 0;  // time spent deciding admissibility
};

class GuaranteedSolver {
 public:
  virtual ~GuaranteedSolver() = default;
  // Solves every target over one candidate set (a solver may reuse work
  // between targets, e.g. a warm-started basis).
  virtual std::vector<TargetSolution> SolveAll(const AdmissibleSet& set, const std::vector<Target>& targets) = 0;
  // Solves every target over the admissible candidates of a grid, i.e. over
  // BuildAdmissibleSet(grid, Q, bounds). The default builds that set and calls
  // SolveAll; the fast solver never materialises it (memory independent of the
  // grid). When some group has no admissible candidate nothing is solved: the
  // result is empty and `info` tells which group.
  virtual std::vector<TargetSolution> SolveGrid(const Grid& grid, const Eigen::Matrix3d& Q, const SignBounds& bounds,
                                                const std::vector<Target>& targets, GridSolveInfo& info);
};

std::unique_ptr<GuaranteedSolver> MakeSolver(const SolverOptions& options);

// Σ w f̄ − a for a support given by angles and groups (for checks and tests).
Vector18 UnbiasednessResidual(const Eigen::Matrix3d& Q, const std::vector<WeightedPoint>& weights, const Vector18& a);

namespace internal {
// Shared by the solvers: turn dense per-candidate weights into a polished support.
void FinishSolution(const AdmissibleSet& set, const std::vector<double>& candidate_weights,
                    const SolverOptions& options, TargetSolution& solution);
// Fills lower_bound and optimality_gap from a dual vector λ (one pass over the
// candidates); returns whether the gap is within the tolerance.
bool CertifyOptimality(const AdmissibleSet& set, const Vector18& lambda, const SolverOptions& options,
                       TargetSolution& solution);
}  // namespace internal

}  // namespace standcal::estimator
