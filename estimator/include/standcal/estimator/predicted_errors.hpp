#pragma once
// A plan's guaranteed errors predicted before anything is measured, for a
// given σ: per target σ·Σ|w| (the plan's weights do not depend on σ) plus the
// fine stage's linearisation remainder as ComputeGuaranteedErrors bounds it
// (fine_stage.hpp), run on the planned weights without data: the box descends
// from the a-priori one with the predicted errors, about the a-priori corner
// where |e_p + γ_p| is largest. The measured run recomputes both from its
// reached angles and data (docs/estimator.md §Accuracy-driven runs).
#include <string>
#include <vector>

#include "standcal/estimator/plan.hpp"

namespace standcal::estimator {

// The a-priori half-widths |t_k| ≤ prior_k in the model's target order
// (Targets(convention)): the admissibility bounds on the stand errors and the
// mounting angles (u12 bounds |θ3|, u13 |θ2|, u23 |θ1|: U⁰ = −[θ]ₓ), the
// envelope on the rest; the biases have none (+inf: the model is linear in them).
Vector18 PriorHalfWidths(const PlanOptions& options);

struct PredictedError {
  std::string name;
  double sum_abs_w = 0;  // Σ|w|, units of σ
  double noise = 0;      // σ·Σ|w|
  double remainder = 0;  // Σ|w|·R̄ over the descended box
  double total = 0;
};

// In plan.targets order. Targets whose name is not one of the convention's
// get remainder 0 (they cannot be estimated either; the run refuses them).
std::vector<PredictedError> PredictGuaranteedErrors(const Plan& plan, double sigma);

}  // namespace standcal::estimator
