#pragma once
// MODEL.md §8's exact model of the stand and the block, written out again for
// tests that check the calibration against it. Deliberately independent of
// sim/ and estimator/ (its own rotation formulas), so that a shared mistake
// cannot make a test pass.
#include <Eigen/Dense>

#include <cmath>

namespace independent_model {

using M3 = Eigen::Matrix3d;
using V3 = Eigen::Vector3d;

// Frame rotations: coordinates in the rotated frame (MODEL.md §8).
inline M3 RotX(double t) {
  const double c = std::cos(t), s = std::sin(t);
  return (M3() << 1, 0, 0, 0, c, s, 0, -s, c).finished();
}
inline M3 RotY(double t) {
  const double c = std::cos(t), s = std::sin(t);
  return (M3() << c, 0, -s, 0, 1, 0, s, 0, c).finished();
}
inline M3 RotZ(double t) {
  const double c = std::cos(t), s = std::sin(t);
  return (M3() << c, s, 0, -s, c, 0, 0, 0, 1).finished();
}
inline M3 Cross(const V3& v) { return (M3() << 0, -v(2), v(1), v(2), 0, -v(0), -v(1), v(0), 0).finished(); }
// exp([v]ₓ) by Rodrigues' formula.
inline M3 ExpCross(const V3& v) {
  const double t = v.norm();
  if (t == 0) return M3::Identity();
  const M3 K = Cross(v / t);
  return M3::Identity() + std::sin(t) * K + (1 - std::cos(t)) * K * K;
}

struct Stand {
  double kappa = 0, alpha_star = 0, epsilon = 0, dalpha = 0, dbeta = 0;
  M3 Q = M3::Identity();
  V3 vartheta = V3::Zero();
  double g = 9.80665;
};

// The true specific force in the block's axes when the encoders read (α̃, β̃), radians.
inline V3 TrueForce(const Stand& s, double alpha_read, double beta_read) {
  const double alpha = alpha_read - s.dalpha + s.alpha_star;
  const double beta = beta_read - s.dbeta;
  const V3 up(-std::sin(s.kappa), 0, std::cos(s.kappa));
  const V3 f_f = s.g * RotZ(beta) * RotY(s.epsilon) * RotX(alpha) * up;
  return ExpCross(-s.vartheta) * s.Q * f_f;
}

}  // namespace independent_model
