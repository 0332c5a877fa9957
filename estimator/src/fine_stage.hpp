#pragma once
// The fine stage (docs/estimator.md §Estimates from measurements, steps 2–4):
// the plan's estimators applied to the exact model linearised at the current
// estimate, iterated; then the guaranteed errors with the remainder bound.
// Internal to estimates.cpp; tested through EstimateFromMeasurements.
#include <map>
#include <string>
#include <vector>

#include "standcal/estimator/estimates.hpp"
#include "standcal/estimator/measurement_model.hpp"

namespace standcal::estimator::internal {

// A measurement some target's estimator uses: (plan position, group), with
// the sign of its input that the plan assumed (that of M_p at the planned angles).
struct FinePoint {
  int position = -1;
  int group = 0;
  bool positive = true;
};

// One measured position in the units the model works in.
struct FineMeasured {
  double alpha = 0, beta = 0;                   // reached (encoder) angles, radians
  Eigen::Vector3d z = Eigen::Vector3d::Zero();  // MeasurementZ
};

struct FineProblem {
  const ExactMeasurementModel* model = nullptr;
  std::vector<FinePoint> points;
  std::map<int, FineMeasured> measured;
  Eigen::MatrixXd planned_weights;  // targets × points, targets in the model's (Targets()) order
  Matrix18 A;                       // the targets' a vectors as rows, same order
  std::vector<int> support_size;    // per target: the plan's number of weighted points
};

struct FineLinearisation {
  Vector18 t0 = Vector18::Zero();  // where the model was linearised
  Eigen::MatrixXd jacobian_x;      // points × 18: ∂z/∂x̄ = ∂z/∂t · A
  Eigen::VectorXd residual;        // points: z − h(t0)
};

struct FineWeights {
  bool ok = false;
  std::string message;
  Eigen::MatrixXd W;                // targets × points, unbiased: W J_x = A
  std::vector<std::string> method;  // per target
};

struct FineResult {
  bool ok = false;
  std::string message;
  Vector18 estimate = Vector18::Zero();  // t̂
  FineLinearisation last;                // the final linearisation (at t̂'s predecessor)
  FineWeights weights;                   // the final estimators
  Vector18 last_update = Vector18::Zero();
  FineStageReport report;
};

FineLinearisation Linearise(const FineProblem& problem, const Vector18& t0);
// The paper's recomputation for the reached angles (MODEL.md §6), on any
// Jacobian: as planned when still unbiased, the 18×18 system on a full
// support, otherwise the compensation A Ã⁻¹ W.
FineWeights RecomputeWeights(const FineProblem& problem, const Eigen::MatrixXd& jacobian_x);

// Iterates from `start` until the update is below options.update_tolerance of
// the smallest guaranteed error σΣ|w̃| (sigma > 0), or of 1e-9 (sigma == 0).
FineResult RunFineStage(const FineProblem& problem, const Vector18& start, double sigma,
                        const FineStageOptions& options);

// Guaranteed errors of the final estimators: e_k = σΣ_i|w̃_ki| + Σ_i |w̃_ki| R̄_i,
// R̄_i the remainder bound of point i over a box |t − t0| ≤ b that provably
// holds the truth. The box descends from the a-priori one (`prior`: |t_k| ≤
// prior_k; +inf where there is no bound, as for the biases, on which the model
// is linear): if the truth is in b then |t̂ − t| ≤ e(b), so it is also in
// min(b, e(b) + |t̂ − t0|); repeated until the box stops shrinking. No step
// assumes what it proves. If the box does not shrink to the size of the noise
// bound, the a-priori bounds are too wide for the model's curvature and
// `established` is false (docs/estimator.md §The envelope).
struct GuaranteedErrors {
  bool established = false;
  std::string message;
  Vector18 noise = Vector18::Zero();      // σΣ|w̃|
  Vector18 remainder = Vector18::Zero();  // Σ|w̃|R̄
  Vector18 total = Vector18::Zero();
  Vector18 box = Vector18::Zero();  // half-widths around t0 that hold the truth
  double remainder_max = 0;         // max R̄_i over the estimator's points
  int rounds = 0;
};
GuaranteedErrors ComputeGuaranteedErrors(const FineProblem& problem, const FineResult& fine, double sigma,
                                         const Vector18& prior);

}  // namespace standcal::estimator::internal
