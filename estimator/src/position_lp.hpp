#pragma once
// One target's feasibility LP over a pool of stand positions, as the joint
// plan searches use it (joint_plan.cpp, multi_block/multi_block_plan.cpp):
// w ≥ 0 on signed columns s·f̄_j with Σ w s f̄ = a and Σ w within the budget.
// A position is switched off by setting its columns' upper bounds to 0, so a
// re-check is a warm-started dual simplex from the previous basis (bounds
// changed only).
#include <ClpSimplex.hpp>

#include <vector>

namespace standcal::estimator::internal {

struct PositionLp {
  std::vector<int> position;                 // per column: pool position id
  std::vector<std::vector<int>> columns_at;  // per pool position: its columns
  ClpSimplex lp;
  bool Ok() const { return lp.status() == 0; }
  // The current solution puts weight on position p.
  bool Uses(int p) const {
    const double* x = lp.primalColumnSolution();
    for (int c : columns_at[size_t(p)])
      if (x[c] > 1e-12) return true;
    return false;
  }
  void SetPosition(int p, bool on) {
    for (int c : columns_at[size_t(p)]) lp.setColumnUpper(c, on ? COIN_DBL_MAX : 0.0);
  }
};

}  // namespace standcal::estimator::internal
