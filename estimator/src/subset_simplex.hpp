#pragma once
// A dense simplex for the LP of MODEL.md §5 restricted to a few columns
// (internal; the joint plan's whole-grid exchange solves hundreds of
// thousands of these, each over the candidates of 5–30 positions):
//
//   minimise  Σ_j |w_j| + M Σ_i |e_i|   subject to   Σ_j w_j g_j + e = a   (18 rows)
//
// j over the caller's columns g_j (regressors), e the 18 elastic columns e_i
// at cost M. Weights are free, so every nonsingular basis is primal feasible;
// the basis of the elastic columns is one, so the LP always has an optimum and
// a bounded dual λ, whether or not the columns span a (a set that cannot
// represent a pays M per unit of the elastic part). With M far above any
// useful Σ|w|, the optimum without elastic weight is the restricted LP's.
//
// Method: the fast solver's pool simplex (fast_solver.cpp, SimplexOnPool)
// with per-column costs: the basis is refactorised each iteration (an 18×18
// LU), λ = B⁻ᵀ(c_B ∘ sign w_B), a column enters when |g_jᵀλ| > c_j, and the
// long-step ratio test lets basic weights pass through zero while the
// objective still decreases (each crossing raises the slope by 2 c_i |Δw_i|).
// Dantzig pricing, Bland's rule after a run of degenerate pivots.
//
// Warm start: the caller keeps a SubsetBasis between solves. Basic columns
// that are no longer offered are replaced by elastic columns chosen to keep
// the basis nonsingular, so a solve after removing or adding a position
// usually needs a handful of pivots.
//
// The result steers a search only: the joint plan's chosen positions are
// always re-solved by Clp and dual-certified (joint_plan.cpp, ResolveOnPoints).
#include <array>
#include <limits>

#include "standcal/estimator/model.hpp"

namespace standcal::estimator::internal {

struct SubsetBasis {
  // Per basis slot: the caller's column id (≥ 0), or −1 − i for elastic column i.
  std::array<int, kNumParameters> id;
  std::array<double, kNumParameters> sign;
  SubsetBasis() {
    for (int i = 0; i < kNumParameters; ++i) id[size_t(i)] = -1 - i, sign[size_t(i)] = 1.0;
  }
};

struct SubsetLpResult {
  bool ok = false;  // false: numerical trouble (the basis is then reset to the elastic one)
  double value = std::numeric_limits<double>::infinity();  // Σ|w| + M Σ|e|
  double elastic = 0;                                      // Σ|e|: 0 when the columns represent a
  Vector18 lambda = Vector18::Zero();                      // the optimal dual
  Vector18 weight = Vector18::Zero();                      // per basis slot
  int iterations = 0;
};

// G: 18×n, column-major (column c at G + 18 c); ids: the n columns' ids, distinct and ≥ 0.
SubsetLpResult SolveSubsetLp(const double* G, const int* ids, int n, const Vector18& a, double elastic_cost,
                             SubsetBasis& basis);

}  // namespace standcal::estimator::internal
