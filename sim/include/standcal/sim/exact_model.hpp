#pragma once
// The exact (nonlinear) stand-and-block model of MODEL.md §8 and the truth it
// implies in the estimator's terms (x̄ and the targets aᵀx̄ of A1 / A2).
//
// Angles in radians. Rotations are frame rotations (coordinates in the rotated
// frame): Rx(t) = [[1,0,0],[0,c,s],[0,-s,c]] etc., as in MODEL.md §8.
#include <Eigen/Dense>

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "standcal/estimator/model.hpp"
#include "standcal/sim/options.hpp"

namespace standcal::sim {

Eigen::Matrix3d Rx(double t);
Eigen::Matrix3d Ry(double t);
Eigen::Matrix3d Rz(double t);
Eigen::Matrix3d Skew(const Eigen::Vector3d& v);  // [v]ₓ, [v]ₓ b = v × b
// exp([w]ₓ) by Rodrigues' formula (exact for any |w|).
Eigen::Matrix3d ExpSkew(const Eigen::Vector3d& w);

// The true constant errors of one run.
struct TrueErrors {
  double kappa = 0, alpha_star = 0, epsilon = 0, dalpha = 0, dbeta = 0;  // rad
  Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();
  Eigen::Vector3d gamma_plus = Eigen::Vector3d::Zero();
  Eigen::Vector3d gamma_minus = Eigen::Vector3d::Zero();
  Eigen::Matrix3d gamma_offdiag = Eigen::Matrix3d::Zero();  // diagonal is ignored
  Eigen::Vector3d vartheta = Eigen::Vector3d::Zero();       // rad
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();           // Δf⁰, m/s²
  double g = 9.81;
  double g_model = 9.81;

  // Γ with the diagonal chosen per accelerometer by the sign of its input.
  Eigen::Matrix3d Gamma(const Eigen::Vector3d& f_z) const;
  Eigen::Matrix3d GammaPlus() const;   // diagonal = Γ_pp⁺
  Eigen::Matrix3d GammaMinus() const;  // diagonal = Γ_pp⁻
};

// The stand's errors with block `block`'s (0: the first; SimOptions::Block()).
TrueErrors ErrorsFromOptions(const SimOptions& options);
TrueErrors ErrorsFromOptions(const SimOptions& options, size_t block);

// Physical angles turned from the encoder readings: α = α̃ − Δα + α*, β = β̃ − Δβ.
double TurnedAlpha(const TrueErrors& e, double alpha_reading);
double TurnedBeta(const TrueErrors& e, double beta_reading);
// Encoder readings (noise-free) for given physical angles (the inverse).
double AlphaReading(const TrueErrors& e, double alpha_turned);
double BetaReading(const TrueErrors& e, double beta_turned);

// f_z = exp(−[ϑ]ₓ) Q g Rz(β) Ry(ε) Rx(α) up, up = (−sin κ, 0, cos κ), for the
// physical angles turned (α, β). m/s².
Eigen::Vector3d TrueSpecificForce(const TrueErrors& e, double alpha_turned, double beta_turned);
// f̃ = (I + Γ) f_z + Δf⁰ for a given true specific force (no noise). m/s².
Eigen::Vector3d ExactReadingFromForce(const TrueErrors& e, const Eigen::Vector3d& f_z);
// The same, for the encoder readings (α̃, β̃) of a static position.
Eigen::Vector3d ExactReading(const TrueErrors& e, double alpha_reading, double beta_reading);
// z = (f̃ − ĝ Q m(α̃, β̃)) / ĝ, the measurement of MODEL.md §2 (noise-free).
Eigen::Vector3d ExactMeasurement(const TrueErrors& e, double alpha_reading, double beta_reading);

// The true x̄ (MODEL.md §8): (κ, Δα − α*, ε); U_pp± = Γ_pp± − Δg/ĝ;
// U_pj = Γ_pj + (−[ϑ − Δβ Q e₃]ₓ)_pj; w = Δf⁰ / ĝ.
estimator::Vector18 TrueParameterVector(const TrueErrors& e);

struct NamedValue {
  std::string name;
  double value = 0;
  std::string unit;
};

// The estimator's exact parameters (its 18 targets, estimator::Targets(c)
// order) for these physical errors: see estimator/measurement_model.hpp. For a
// Γ of the convention's structure they are (κ, Δα − α*, ε), U_pp± =
// (g/ĝ)(1 + Γ_pp±) − 1, Γ′ = (g/ĝ)Γ, θ = the rotation vector of
// exp(−[ϑ]ₓ)·exp(Δβ[Qe₃]ₓ), w = Δf⁰/ĝ — MODEL.md §8's x̄ to first order.
estimator::Vector18 ExactTargets(const TrueErrors& e, estimator::Convention c);

struct Truth {
  TrueErrors errors;
  estimator::Vector18 x = estimator::Vector18::Zero();  // MODEL.md §8's x̄ (first order)
  std::vector<NamedValue> parameters;                   // x̄ by estimator::ParameterNames()
  // ExactTargets(kA1 / kA2): what estimates are compared with.
  std::vector<NamedValue> targets_a1;
  std::vector<NamedValue> targets_a2;
  // aᵀx̄ (MODEL.md §8's first-order truth), for reference.
  std::vector<NamedValue> first_order_a1;
  std::vector<NamedValue> first_order_a2;
  // Value of a target by name; nullopt if the convention has no such target.
  std::optional<double> Target(estimator::Convention c, const std::string& name) const;
};

Truth ComputeTruth(const TrueErrors& e);

// YAML text: physical: {...}, x: {name: value}, targets: {A1: {...}, A2: {...}}.
// `header` lines (e.g. seed, structure) are written first as key: value.
std::string TruthToYaml(const Truth& truth, const std::vector<std::pair<std::string, std::string>>& header = {});
// Several blocks on one stand (standsim's truth.yaml): the first block's truth
// as above (its layout for readers of one block), then `blocks:`, a list with
// every block's (index, its `block_headers[i]` lines, physical, x, targets,
// targets_first_order, units), the first block included.
// The truth file of a run with these options (standsim --truth-out, the fake
// backend's truth.yaml): every block's truth as above, headed by the seed
// and the first block's gamma_structure, each block's entry by its own.
std::string TruthFileYaml(const SimOptions& options);
std::string TruthToYaml(const std::vector<Truth>& truths,
                        const std::vector<std::pair<std::string, std::string>>& header,
                        const std::vector<std::vector<std::pair<std::string, std::string>>>& block_headers);

}  // namespace standcal::sim
