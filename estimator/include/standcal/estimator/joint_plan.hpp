#pragma once
// The joint plan (issue 6 §2): one set of stand positions P for all targets,
// every target using every admissible group at every position of P (all three
// accelerometers are read at every position), such that each target's optimal
// guaranteed error restricted to P's candidates is at most (1 + tolerance)×
// its own optimum on the full grid; |P| as small as we can make it.
//
// Method (joint_plan.cpp):
//  1. Own optima and dual certificates λ_k on the full grid (fast solver). By
//     complementary slackness a candidate j can carry weight in an optimal
//     estimator of target k only when |f̄_jᵀλ̂_k| = 1 (λ̂_k = λ_k normalised to
//     dual feasibility); within (1+tol) of the optimum the weight on j is
//     bounded by tol·opt_k / (1 − |f̄_jᵀλ̂_k|). The pool keeps the pairs
//     (k, j) with slack 1 − |f̄_jᵀλ̂_k| ≤ pool_slack: at tolerance 0 (slack
//     1e-6) it provably contains every usable candidate, so the MILP bound
//     below is a lower bound on the whole grid.
//  2. Group-sparse LP over the pool: minimise Σ_p c_p t_p subject to, for each
//     target k, Σ w_k f̄ = a_k, Σ|w_k| ≤ B_k = (1+tol)·opt_k, and
//     Σ_{j at p} |w_kj| ≤ B_k t_p; iteratively reweighted (c_p = 1/(t_p + ε)),
//     each support pruned greedily with exact re-solves on the candidates of
//     the remaining positions (all groups).
//  3. The same model with binary t_p solved by Cbc (time limit), started from
//     the best pruned set; its best bound is the reported lower bound.
//  4. Every target re-solved (Clp, dual-certified) on exactly the chosen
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

}  // namespace standcal::estimator
