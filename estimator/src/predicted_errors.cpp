// A plan's guaranteed errors before measuring: see predicted_errors.hpp.
#include "standcal/estimator/predicted_errors.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "standcal/estimator/measurement_model.hpp"

namespace standcal::estimator {

Vector18 PriorHalfWidths(const PlanOptions& o) {
  const CanonicalIndex& ix = CanonicalIndices();
  Vector18 p = Vector18::Constant(std::numeric_limits<double>::infinity());
  for (int k = 0; k < 3; ++k) {
    p(ix.v[k]) = o.bounds.v_max(k);
    p(ix.scale_plus[k]) = p(ix.scale_minus[k]) = o.envelope.scale_max;
  }
  p(ix.gamma21) = p(ix.gamma31) = p(ix.gamma32) = o.envelope.misalignment_max;
  p(ix.theta[0]) = o.bounds.u23;
  p(ix.theta[1]) = o.bounds.u13;
  p(ix.theta[2]) = o.bounds.u12;
  return p;
}

std::vector<PredictedError> PredictGuaranteedErrors(const Plan& plan, double sigma) {
  const PlanOptions& o = plan.options;
  const ExactMeasurementModel model(o.convention, o.Q);
  const std::vector<Target> canonical = Targets(o.convention);
  const size_t n = plan.targets.size();
  std::vector<int> to_canonical(n, -1);
  for (size_t k = 0; k < n; ++k)
    for (int c = 0; c < kNumParameters && c < int(canonical.size()); ++c)
      if (canonical[size_t(c)].name == plan.targets[k].target.name) to_canonical[k] = c;

  std::vector<PredictedError> out(n);
  // Each weight's input sign as the plan assumed it (M_p at the planned angles).
  std::vector<std::vector<bool>> positive(n);
  double min_noise = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < n; ++k) {
    const TargetSolution& t = plan.targets[k];
    out[k].name = t.target.name;
    for (const WeightedPoint& w : t.weights) {
      out[k].sum_abs_w += std::abs(w.weight);
      const Eigen::Vector3d M = o.Q * NominalForce(w.alpha_deg * kDegToRad, w.beta_deg * kDegToRad);
      positive[k].push_back(M(w.group) >= 0);
    }
    out[k].noise = sigma * out[k].sum_abs_w;
    out[k].total = out[k].noise;
    if (out[k].noise > 0) min_noise = std::min(min_noise, out[k].noise);
  }
  // The linearisation point: the a-priori corner with every bounded entry at
  // its bound (largest |e_p + γ_p|), biases 0; the box about it as the fine
  // stage starts it (prior + |t0|).
  const Vector18 prior = PriorHalfWidths(o);
  Vector18 t0 = Vector18::Zero(), box;
  for (int c = 0; c < kNumParameters; ++c) {
    if (std::isfinite(prior(c))) t0(c) = prior(c);
    box(c) = std::isfinite(prior(c)) ? prior(c) + std::abs(t0(c)) : 1.0;
  }
  // The fine stage stops when its update is below 1e-3 of the smallest noise
  // bound: |t̂ − t0| at most that.
  const double offset = std::isfinite(min_noise) ? 1e-3 * min_noise : 0.0;
  for (int round = 0; round < 200; ++round) {
    for (size_t k = 0; k < n; ++k) {
      const TargetSolution& t = plan.targets[k];
      double r = 0;
      for (size_t j = 0; j < t.weights.size(); ++j)
        r += std::abs(t.weights[j].weight) * model.RemainderBound(t0, box, t.weights[j].group, positive[k][j]);
      out[k].remainder = to_canonical[k] >= 0 ? r : 0.0;
      out[k].total = out[k].noise + out[k].remainder;
    }
    Vector18 next = box;
    for (size_t k = 0; k < n; ++k)
      if (to_canonical[k] >= 0 && std::isfinite(prior(to_canonical[k])))
        next(to_canonical[k]) = std::min(box(to_canonical[k]), out[k].total + offset);
    const double shrink = ((box - next).array() / box.array().max(1e-300)).maxCoeff();
    box = next;
    if (shrink < 1e-9) break;
  }
  return out;
}

}  // namespace standcal::estimator
