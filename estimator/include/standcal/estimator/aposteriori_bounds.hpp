#pragma once
// A-posteriori guaranteed intervals (docs/estimator.md §A-posteriori intervals).
// The a-priori bound σΣ|w| holds for any data; the data at hand narrow it: the
// true targets t lie in
//
//   { t : |r_i − J_i (t − t0)| ≤ σ + remainder_i for every row i,  |t_j − t0_j| ≤ box_j }
//
// (the box is the a-priori guaranteed one, which holds whenever the run's σ does,
// and is where the remainder bounds hold). For each target the interval is
// [min t_k, max t_k] over that polytope: two LPs per target (Clp, one model
// re-used with different objectives). Each end is certified by weak duality
// from the LP's row duals — for any multipliers y,
//   max c·d ≤ Σ_i max(y_i l_i, y_i u_i) + Σ_j max((c − Jᵀy)_j lb_j, (c − Jᵀy)_j ub_j)
// — so an inexact LP solution can only widen the interval, never narrow it.
#include <string>

#include "standcal/estimator/linearized_data.hpp"

namespace standcal::estimator {

struct AposterioriBox {
  bool feasible = false;  // false: no parameter vector fits the data within σ (inconsistent)
  std::string message;
  Vector18 lower = Vector18::Zero();
  Vector18 upper = Vector18::Zero();
  Vector18 centre() const { return 0.5 * (lower + upper); }
  Vector18 half_width() const { return 0.5 * (upper - lower); }
};

[[nodiscard]] AposterioriBox ComputeAposterioriBox(const LinearizedData& data, double sigma,
                                                   const Vector18& box_half_width);

}  // namespace standcal::estimator
