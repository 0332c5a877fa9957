// The exact measurement model in the targets' parameters (measurement_model.hpp,
// MODEL.md §8). Everything is closed-form: z, its Jacobian, and the remainder
// bound; a test compares the Jacobian with finite differences and J(0)·A with
// the linear regressors of MODEL.md §2–3.
#include "standcal/estimator/measurement_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace standcal::estimator {

namespace {

// d/dt of the frame rotations of MODEL.md §8 (model.cpp).
Eigen::Matrix3d DerivRx(double t) {
  const double c = std::cos(t), s = std::sin(t);
  Eigen::Matrix3d D;
  D << 0, 0, 0, 0, -s, c, 0, -c, -s;
  return D;
}
Eigen::Matrix3d DerivRy(double t) {
  const double c = std::cos(t), s = std::sin(t);
  Eigen::Matrix3d D;
  D << -s, 0, -c, 0, 0, 0, c, 0, -s;
  return D;
}

// The left Jacobian of SO(3): ∂/∂φ_k exp([φ]ₓ) = [J_l(φ) e_k]ₓ exp([φ]ₓ).
Eigen::Matrix3d LeftJacobian(const Eigen::Vector3d& phi) {
  const double a = phi.norm();
  const Eigen::Matrix3d K = CrossMatrix(phi);
  double c1, c2;  // (1 − cos a)/a², (a − sin a)/a³
  if (a < 1e-4) {
    c1 = 0.5 - a * a / 24.0;
    c2 = 1.0 / 6.0 - a * a / 120.0;
  } else {
    c1 = (1 - std::cos(a)) / (a * a);
    c2 = (a - std::sin(a)) / (a * a * a);
  }
  return Eigen::Matrix3d::Identity() + c1 * K + c2 * K * K;
}

}  // namespace

Eigen::Matrix3d CrossMatrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d k;
  k << 0, -v(2), v(1), v(2), 0, -v(0), -v(1), v(0), 0;
  return k;
}

Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& phi) {
  const double a = phi.norm();
  const Eigen::Matrix3d K = CrossMatrix(phi);
  double s1, c1;  // sin a / a, (1 − cos a)/a²
  if (a < 1e-4) {
    s1 = 1 - a * a / 6.0;
    c1 = 0.5 - a * a / 24.0;
  } else {
    s1 = std::sin(a) / a;
    c1 = (1 - std::cos(a)) / (a * a);
  }
  return Eigen::Matrix3d::Identity() + s1 * K + c1 * K * K;
}

Eigen::Vector3d VectorFromRotation(const Eigen::Matrix3d& R) {
  const double cos_a = std::clamp((R.trace() - 1) / 2, -1.0, 1.0);
  const double a = std::acos(cos_a);
  const Eigen::Vector3d axis_sin(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));  // 2 sin a · axis
  if (a < 1e-4) return 0.5 * (1 + a * a / 6.0) * axis_sin;
  return a / (2 * std::sin(a)) * axis_sin;
}

const CanonicalIndex& CanonicalIndices() {
  // The order of estimator::Targets() (model.cpp); the constructor of
  // ExactMeasurementModel checks the names against it.
  static const CanonicalIndex index{{0, 1, 2}, {3, 5, 7}, {4, 6, 8}, 9, 10, 11, {14, 13, 12}, {15, 16, 17}};
  return index;
}

ExactMeasurementModel::ExactMeasurementModel(Convention convention, const Eigen::Matrix3d& Q)
    : convention_(convention), Q_(Q) {
  static const char* expected[kNumParameters] = {"kappa",     "dalpha_minus_alpha_star",
                                                 "epsilon",   "U11_plus",
                                                 "U11_minus", "U22_plus",
                                                 "U22_minus", "U33_plus",
                                                 "U33_minus", "Gamma21",
                                                 "Gamma31",   "Gamma32",
                                                 "theta3",    "theta2",
                                                 "theta1",    "w1",
                                                 "w2",        "w3"};
  const auto targets = Targets(convention);
  for (int k = 0; k < kNumParameters; ++k)
    if (targets[k].name != expected[k])
      throw std::logic_error("estimator::Targets() order changed; measurement_model.cpp must follow");
}

ExactParameters ExactMeasurementModel::FromTargets(const Vector18& t) const {
  const CanonicalIndex& ix = CanonicalIndices();
  ExactParameters p;
  for (int k = 0; k < 3; ++k) {
    p.v(k) = t(ix.v[k]);
    p.scale_plus(k) = t(ix.scale_plus[k]);
    p.scale_minus(k) = t(ix.scale_minus[k]);
    p.theta(k) = t(ix.theta[k]);
    p.w(k) = t(ix.w[k]);
  }
  p.misalignment(1, 0) = t(ix.gamma21);
  p.misalignment(2, 0) = t(ix.gamma31);
  p.misalignment(2, 1) = t(ix.gamma32);
  if (convention_ == Convention::kA2) {
    p.misalignment(0, 1) = t(ix.gamma21);
    p.misalignment(0, 2) = t(ix.gamma31);
    p.misalignment(1, 2) = t(ix.gamma32);
  }
  return p;
}

Vector18 ExactMeasurementModel::ToTargets(const ExactParameters& p) const {
  const CanonicalIndex& ix = CanonicalIndices();
  Vector18 t = Vector18::Zero();
  for (int k = 0; k < 3; ++k) {
    t(ix.v[k]) = p.v(k);
    t(ix.scale_plus[k]) = p.scale_plus(k);
    t(ix.scale_minus[k]) = p.scale_minus(k);
    t(ix.theta[k]) = p.theta(k);
    t(ix.w[k]) = p.w(k);
  }
  t(ix.gamma21) = p.misalignment(1, 0);
  t(ix.gamma31) = p.misalignment(2, 0);
  t(ix.gamma32) = p.misalignment(2, 1);
  return t;
}

Eigen::Vector3d ExactMeasurementModel::InputDirection(const Vector18& t, double alpha, double beta) const {
  const ExactParameters p = FromTargets(t);
  const Eigen::Vector3d c(-std::sin(p.v(0)), 0.0, std::cos(p.v(0)));  // Ry(κ) e₃ = up
  const Eigen::Vector3d n = Q_ * FrameRotationZ(beta) * FrameRotationY(p.v(2)) * FrameRotationX(alpha - p.v(1)) * c;
  return RotationFromVector(-p.theta) * n;
}

ExactMeasurementModel::Evaluation ExactMeasurementModel::Evaluate(const Vector18& t, double alpha, double beta) const {
  const Eigen::Vector3d u = InputDirection(t, alpha, beta);
  return Evaluate(t, alpha, beta, {u(0) > 0, u(1) > 0, u(2) > 0});
}

ExactMeasurementModel::Evaluation ExactMeasurementModel::Evaluate(const Vector18& t, double alpha, double beta,
                                                                  const std::array<bool, 3>& positive) const {
  const CanonicalIndex& ix = CanonicalIndices();
  const ExactParameters p = FromTargets(t);
  const double kappa = p.v(0), nu = p.v(1), eps = p.v(2);
  const double a = alpha - nu;
  // n = Q Rz(β) Ry(ε) Rx(a) c,  c = Ry(κ) e₃.
  const Eigen::Vector3d c(-std::sin(kappa), 0.0, std::cos(kappa));
  const Eigen::Vector3d dc(-std::cos(kappa), 0.0, -std::sin(kappa));
  const Eigen::Matrix3d QRz = Q_ * FrameRotationZ(beta);
  const Eigen::Matrix3d Rye = FrameRotationY(eps), Rxa = FrameRotationX(a);
  const Eigen::Vector3d n = QRz * Rye * Rxa * c;
  Eigen::Matrix3d dn;  // columns ∂n/∂κ, ∂n/∂ν, ∂n/∂ε
  dn.col(0) = QRz * Rye * Rxa * dc;
  dn.col(1) = -(QRz * Rye * DerivRx(a) * c);
  dn.col(2) = QRz * DerivRy(eps) * Rxa * c;
  const Eigen::Matrix3d R = RotationFromVector(-p.theta);
  const Eigen::Vector3d u = R * n;
  const Eigen::Matrix3d Jl = LeftJacobian(-p.theta);
  Eigen::Matrix3d du_dtheta;  // ∂u/∂θ_k = −(J_l(−θ) e_k) × u
  for (int k = 0; k < 3; ++k) du_dtheta.col(k) = -Jl.col(k).cross(u);
  const Eigen::Matrix3d du_dv = R * dn;

  Eigen::Matrix3d G = Eigen::Matrix3d::Identity() + p.misalignment;
  for (int q = 0; q < 3; ++q) G(q, q) += positive[q] ? p.scale_plus(q) : p.scale_minus(q);

  Evaluation e;
  e.input = u;
  const Eigen::Vector3d m = Q_ * NominalForce(alpha, beta);
  e.z = G * u + p.w - m;
  for (int q = 0; q < 3; ++q) {
    const Eigen::RowVector3d g = G.row(q);
    for (int k = 0; k < 3; ++k) {
      e.jacobian(q, ix.v[k]) = g.dot(du_dv.col(k));
      e.jacobian(q, ix.theta[k]) = g.dot(du_dtheta.col(k));
    }
    e.jacobian(q, positive[q] ? ix.scale_plus[q] : ix.scale_minus[q]) = u(q);
    e.jacobian(q, ix.w[q]) = 1.0;
  }
  // Misalignments: Γ′_21 multiplies u₁ in row 2, etc.; A2 mirrors them.
  const int gamma_index[3][3] = {
      {-1, ix.gamma21, ix.gamma31}, {ix.gamma21, -1, ix.gamma32}, {ix.gamma31, ix.gamma32, -1}};
  for (int q = 0; q < 3; ++q)
    for (int j = 0; j < 3; ++j) {
      if (q == j) continue;
      if (convention_ == Convention::kA1 && j > q) continue;
      e.jacobian(q, gamma_index[q][j]) += u(j);
    }
  return e;
}

double ExactMeasurementModel::InputDeviationBound(const Vector18& E) {
  const CanonicalIndex& ix = CanonicalIndices();
  const Eigen::Vector3d e_theta(E(ix.theta[0]), E(ix.theta[1]), E(ix.theta[2]));
  return e_theta.norm() + std::abs(E(ix.v[0])) + std::abs(E(ix.v[1])) + std::abs(E(ix.v[2]));
}

double ExactMeasurementModel::RemainderBound(const Vector18& t0, const Vector18& E, int group, bool positive) const {
  const CanonicalIndex& ix = CanonicalIndices();
  const ExactParameters p = FromTargets(t0);
  const double D = InputDeviationBound(E.cwiseAbs());
  // Row `group` of I + Γ′ at t0, and the half-widths of its entries.
  Eigen::RowVector3d row = p.misalignment.row(group);
  row(group) = 1 + (positive ? p.scale_plus(group) : p.scale_minus(group));
  double e_gamma2 = std::pow(E(positive ? ix.scale_plus[group] : ix.scale_minus[group]), 2);
  const int gamma_index[3][3] = {
      {-1, ix.gamma21, ix.gamma31}, {ix.gamma21, -1, ix.gamma32}, {ix.gamma31, ix.gamma32, -1}};
  for (int j = 0; j < 3; ++j) {
    if (j == group) continue;
    if (convention_ == Convention::kA1 && j > group) continue;
    e_gamma2 += std::pow(E(gamma_index[group][j]), 2);
  }
  return 0.5 * row.norm() * D * D + std::sqrt(e_gamma2) * D;
}

}  // namespace standcal::estimator
