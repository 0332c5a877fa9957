#pragma once
// The exact consistency test of a run's data with its σ (docs/estimator.md
// §Consistency): the data are consistent with "every measurement within σ of
// the model" exactly when
//
//   σ_min = min_d max_i |r_i − J_i d| ≤ σ          (a Chebyshev fit; an LP)
//
// on the linearised data (linearized_data.hpp), up to the remainder bound.
// Solved with Clp; the answer is certified from both sides: the fitted d is a
// witness (σ_min ≤ the largest residual it leaves, evaluated exactly here), and
// the LP's dual, projected onto Jᵀy = 0, is a lower bound (yᵀr / ‖y‖₁ ≤ σ_min
// for every such y). The rows that reach the maximum at the witness are the
// "active" measurements: the ones to measure again.
#include <string>
#include <vector>

#include "standcal/estimator/linearized_data.hpp"

namespace standcal::estimator {

struct ChebyshevFit {
  bool solved = false;
  std::string message;
  double sigma_min = 0;                 // from the witness (an upper bound on the true minimum)
  double sigma_min_lower = 0;           // from the dual (a lower bound)
  Vector18 witness = Vector18::Zero();  // t0 + d at the optimum
  std::vector<int> active_rows;         // indices into LinearizedData::rows, largest residual first
};

// `scale`: the residuals' typical size (the run's σ), used only to condition the LP.
[[nodiscard]] ChebyshevFit FitChebyshev(const LinearizedData& data, double scale);

}  // namespace standcal::estimator
