#pragma once
// The exact (nonlinear) measurement model of MODEL.md §8, written in the
// estimator's own parameters: the 18 targets of the convention.
//
// Why: the linear model of MODEL.md §2 leaves second-order products (scale
// error × misalignment, stand error × mounting, …) of 1e-5…1e-4 in every
// measurement of a block whose errors are near the a-priori bounds or whose
// scale errors are of MEMS size — above σ, and unaccounted for. The fine stage
// (fine_stage.hpp) therefore linearises *this* model at the current estimate
// and iterates; the remainder of the final linearisation is bounded here.
//
// Parameters ("canonical", docs/estimator.md §The exact model). Under either
// convention the 18 targets are exactly the parameters of
//
//   f̃ / ĝ = (I + Γ′±) · R(θ) · n(v; α̃, β̃) + w,        z = f̃/ĝ − Q m(α̃, β̃),
//
//   n  = Q · Rz(β̃) · Ry(ε) · Rx(α̃ − ν) · Ry(κ) · e₃     (a unit vector; ν = Δα − α*)
//   R(θ) = exp(−[θ]ₓ)                                    (θ: a rotation vector)
//   Γ′± = diag(U11±, U22±, U33±) + the misalignments     (A1: Γ21, Γ31, Γ32 below
//         the diagonal, zero above; A2: the same, mirrored above the diagonal)
//
// with the diagonal entry of row p taken by the sign of that accelerometer's
// input (R n)_p. This is MODEL.md §8 with its non-identifiable splits fixed:
//  * gravity: 1 + U_pp± = (g/ĝ)(1 + Γ_pp±) and Γ′_pj = (g/ĝ)Γ_pj (MODEL.md writes
//    U_pp± = Γ_pp± − Δg/ĝ, its first-order form): the scale factors are found
//    relative to ĝ, "up to the gravity error";
//  * mounting: R(θ) = exp(−[ϑ]ₓ)·exp(Δβ[Qe₃]ₓ) is the whole rotation between the
//    inner frame as the β encoder reads it and the block (MODEL.md: θ = ϑ − Δβ·Qe₃,
//    its first-order form): only this product acts on the readings;
//  * misalignment: Γ′ is lower-triangular (A1) or symmetric (A2), which makes the
//    split of (I + Γ′)R into Γ′ and R unique.
// The linearisation of this model at zero is exactly MODEL.md §2 (a test
// checks J(0)·A = F).
//
// Angles in radians. Groups 0-based. Target vectors are in the order of
// estimator::Targets(convention).
#include <array>

#include "standcal/estimator/model.hpp"

namespace standcal::estimator {

// The physical reading of the canonical parameters.
struct ExactParameters {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();             // κ, Δα − α*, ε
  Eigen::Vector3d scale_plus = Eigen::Vector3d::Zero();    // U_pp⁺
  Eigen::Vector3d scale_minus = Eigen::Vector3d::Zero();   // U_pp⁻
  Eigen::Matrix3d misalignment = Eigen::Matrix3d::Zero();  // Γ′ off the diagonal (zero diagonal)
  Eigen::Vector3d theta = Eigen::Vector3d::Zero();         // θ1, θ2, θ3
  Eigen::Vector3d w = Eigen::Vector3d::Zero();             // biases / ĝ
};

// exp([φ]ₓ) by Rodrigues' formula (exact for any |φ|).
Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& phi);
// The inverse on rotations by less than π: φ with exp([φ]ₓ) = R.
Eigen::Vector3d VectorFromRotation(const Eigen::Matrix3d& R);
// [φ]ₓ, with [φ]ₓ b = φ × b.
Eigen::Matrix3d CrossMatrix(const Eigen::Vector3d& phi);

// Which entries of the target vector a parameter occupies (0-based).
struct CanonicalIndex {
  int v[3];
  int scale_plus[3], scale_minus[3];
  int gamma21, gamma31, gamma32;
  int theta[3];  // θ1, θ2, θ3
  int w[3];
};
const CanonicalIndex& CanonicalIndices();

class ExactMeasurementModel {
 public:
  ExactMeasurementModel(Convention convention, const Eigen::Matrix3d& Q);

  Convention convention() const { return convention_; }
  const Eigen::Matrix3d& Q() const { return Q_; }

  ExactParameters FromTargets(const Vector18& t) const;
  Vector18 ToTargets(const ExactParameters& p) const;

  // The direction of the true specific force in the block's axes, u = R(θ) n
  // (a unit vector), at encoder angles α̃, β̃. Its signs decide Γ′±.
  Eigen::Vector3d InputDirection(const Vector18& t, double alpha, double beta) const;

  // The model's z (3 groups) and its Jacobian ∂z/∂t (3×18) at t, with the
  // scale factor of each row chosen by `positive[p]` (the sign of its input).
  struct Evaluation {
    Eigen::Vector3d z = Eigen::Vector3d::Zero();
    Eigen::Matrix<double, 3, kNumParameters> jacobian = Eigen::Matrix<double, 3, kNumParameters>::Zero();
    Eigen::Vector3d input = Eigen::Vector3d::Zero();  // u = R(θ) n
  };
  Evaluation Evaluate(const Vector18& t, double alpha, double beta, const std::array<bool, 3>& positive) const;
  // The same with each row's sign taken from the input direction at t.
  Evaluation Evaluate(const Vector18& t, double alpha, double beta) const;

  // A rigorous bound on |u(t0 + d) − u(t0)| over |d_j| ≤ half_width_j (any t0):
  // D = |(Eθ1, Eθ2, Eθ3)|₂ + Eκ + Eν + Eε (each elementary rotation moves a unit
  // vector by at most its angle; exp(−[θ]ₓ) by at most |Δθ|₂).
  static double InputDeviationBound(const Vector18& half_width);

  // A rigorous bound on the linearisation remainder of group p,
  //   |z_p(t0 + d) − z_p(t0) − J_p(t0)·d|   over every |d_j| ≤ half_width_j,
  // from the identity (h = (e_p + γ_p)ᵀ u + w_p, bilinear in γ and u)
  //   remainder = (e_p + γ_p(t0))ᵀ (u(t0+d) − u0 − Du·d) + dγ_pᵀ (u(t0+d) − u0)
  // and the facts that every second directional derivative of u has norm at most
  // D² and every first at most D (products of rotations; docs/estimator.md):
  //   ≤ ½ |e_p + γ_p(t0)|₂ D² + |Eγ_p|₂ D.
  double RemainderBound(const Vector18& t0, const Vector18& half_width, int group, bool positive) const;

 private:
  Convention convention_;
  Eigen::Matrix3d Q_;
};

}  // namespace standcal::estimator
