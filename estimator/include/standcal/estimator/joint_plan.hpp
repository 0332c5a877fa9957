#pragma once
// The joint plan: one set of stand positions P for all targets,
// every target using every admissible group at every position of P (all three
// accelerometers are read at every position), such that each target's optimal
// guaranteed error restricted to P's candidates is at most (1 + tolerance)×
// its own optimum on the full grid; |P| as small as we can make it.
//
// Method (joint_plan.cpp):
//  1. Own optima and dual certificates λ_k on the full grid (fast solver). By
//     complementary slackness a candidate j can carry weight in an optimal
//     estimator of target k only when |f̄_jᵀλ̂_k| = 1 (λ̂_k = λ_k normalised to
//     dual feasibility), with the sign of f̄_jᵀλ̂_k; and any sign-consistent
//     unbiased combination of such candidates is optimal (Σ|w| = aᵀλ̂). Within
//     (1+tol) the weight on j is bounded by tol·opt_k / (1 − |f̄_jᵀλ̂_k|).
//  2. Wide pool: every own optimal support, the whole tight sets of the
//     targets with few tight candidates, and the positions tight for the most
//     targets (up to a size cap). Columns: (target, candidate, sign) with
//     dual slack ≤ pool_slack (automatic: 1e-7 at tolerance 0, else 2·tol).
//     Sampled pool: the positions of random-cost optimal vertices of each
//     target over the wide pool (costs favour popular positions).
//  3. Randomised greedy removal on the sampled pool (plan.restarts, fixed
//     seed): drop positions one at a time while every target stays within
//     budget; one Clp model per target, re-checked by warm-started dual
//     simplex only when its current solution uses the dropped position. Then
//     a plateau local search (swap a chosen position for an unchosen one when
//     feasible, then try to drop each). Results are minimal.
//  4. Exact stage (Cbc; binary t_p per position, w ≥ 0 per column, the
//     target's 18 unbiasedness rows and budget row, and w_c ≤ u_c t_p with
//     u_c the largest weight column c can carry within budget — found by one
//     LP per column after a screening pass; this tight big-M is what makes
//     the MILP solvable, see JointSolver::ColumnBounds).
//     Tolerance 0: the pool is rebuilt to hold the whole tight sets of the
//     "core" targets (at most 10,000 tight candidates; 13 of the paper's 18).
//     The MILP over every target there looks for a set smaller than the
//     search's (cutoff); the MILP over the core targets alone bounds every
//     plan on the whole grid. If the first is complete at s positions and the
//     core targets need at least s − 1, s is optimal on the whole grid (a set
//     of s − 1 would be core-tight throughout, so it would lie in the pool).
//     Paper grid: 27 positions, proven optimal.
//     Tolerance > 0: the LP relaxation over the sampled pool bounds (on that
//     pool only); iteratively reweighted relaxations (costs 1/(t_p + ε))
//     each pick a small pool — their support plus the best set — on which
//     the MILP is exact in seconds. Paper grid at 0.05: 14 positions.
//  5. Tolerance > 0: whole-grid exchange (joint_exchange.cpp). The pool
//     holds only positions tight for some target; the exchange drops a
//     position and swaps members for positions of the whole grid (priced by
//     the violated targets' duals, tried by exact subset LPs) until every
//     target is back within budget, then drops again. Paper grid at 0.05:
//     11 positions.
//  6. Every target re-solved (Clp, dual-certified) on exactly the chosen
//     positions' admissible candidates.
#include <vector>

#include "standcal/estimator/plan.hpp"

namespace standcal::estimator {

struct JointResult {
  bool ok = false;
  std::string message;
  std::vector<TargetSolution> targets;  // re-solved on the chosen positions
  JointReport report;                   // union_* left for the caller
};

// `own`: each target's optimal solution over `set` with its dual (`dual`
// non-zero); targets in the same order.
JointResult ComputeJointPlan(const AdmissibleSet& set, const std::vector<TargetSolution>& own,
                             const JointOptions& joint, const SolverOptions& solver);

// The admissible candidates of `set` at the given grid points (alpha_index, beta_index).
AdmissibleSet RestrictToPoints(const AdmissibleSet& set, const std::vector<std::pair<int, int>>& points);

// Every target re-solved (Clp, dual-certified) on exactly the admissible
// candidates of `set` at `points` (grid indices), into `out`. Returns the
// names of the targets not certified optimal there or not within
// (1 + tolerance)(1 + 1e-6) of their own optimum in `own` (empty: all are).
// The last step of every joint plan, and the proof of a cached one.
std::string ResolveOnPoints(const AdmissibleSet& set, const std::vector<TargetSolution>& own,
                            const std::vector<std::pair<int, int>>& points, double tolerance,
                            const SolverOptions& solver, std::vector<TargetSolution>& out);

// Each target's joint error next to its own optimum (same target order).
std::vector<JointTargetReport> CompareWithOwn(const std::vector<TargetSolution>& own,
                                              const std::vector<TargetSolution>& joint);

// The Plan of a joint result: positions in visiting order (options.motion),
// the expected run time, the union of `own`'s plans and its run time for
// comparison, the summary. `seconds`: wall time added to the summary's solve time.
Plan FinishJointPlan(const PlanOptions& options, const Plan& own, JointResult result, double seconds);

}  // namespace standcal::estimator
