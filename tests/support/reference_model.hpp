#pragma once
// An independent implementation of the exact stand-and-block model of
// MODEL.md §8 and of the estimator's exact parameters ("targets",
// docs/estimator.md §The exact model), for tests and benchmarks that must
// not share code with what they check. Rotations are done with unit
// quaternions here (the estimator and the simulator use matrices and
// Rodrigues' formula); nothing from standcal is included but Eigen.
//
// Conventions (MODEL.md §8): frame rotations give coordinates in the rotated
// frame, Rx(t) = [[1,0,0],[0,c,s],[0,−s,c]] etc.; a frame rotation by t about
// axis a equals the active rotation by −t about a.
#include <Eigen/Dense>

#include <array>
#include <cmath>
#include <random>
#include <vector>

namespace standcal::reference {

// Active rotation of vectors by the rotation vector φ (angle |φ| about φ/|φ|).
inline Eigen::Quaterniond Active(const Eigen::Vector3d& phi) {
  const double a = phi.norm();
  if (a == 0) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(a, phi / a));
}
// The rotation vector of an active rotation.
inline Eigen::Vector3d Log(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s < 1e-300) return Eigen::Vector3d::Zero();
  const double angle = 2 * std::atan2(s, q.w());
  return angle / s * q.vec();
}
// Frame rotations of MODEL.md §8 about the coordinate axes, applied to a vector.
inline Eigen::Vector3d FrameX(double t, const Eigen::Vector3d& v) { return Active(Eigen::Vector3d(-t, 0, 0)) * v; }
inline Eigen::Vector3d FrameY(double t, const Eigen::Vector3d& v) { return Active(Eigen::Vector3d(0, -t, 0)) * v; }
inline Eigen::Vector3d FrameZ(double t, const Eigen::Vector3d& v) { return Active(Eigen::Vector3d(0, 0, -t)) * v; }

struct Block {
  // Stand (rad)
  double kappa = 0, alpha_star = 0, epsilon = 0, dalpha = 0, dbeta = 0;
  Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();
  // Block
  Eigen::Vector3d gamma_plus = Eigen::Vector3d::Zero(), gamma_minus = Eigen::Vector3d::Zero();
  Eigen::Matrix3d gamma_off = Eigen::Matrix3d::Zero();  // off-diagonal Γ (diagonal ignored)
  Eigen::Vector3d vartheta = Eigen::Vector3d::Zero();   // exp(−[ϑ]ₓ) = frame rotation by ϑ
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();       // m/s²
  double g = 9.81, g_model = 9.81;
};

// The true specific force in the block's axes at encoder angles (α̃, β̃), m/s².
inline Eigen::Vector3d TrueForce(const Block& b, double alpha_reading, double beta_reading) {
  const double alpha = alpha_reading - b.dalpha + b.alpha_star;
  const double beta = beta_reading - b.dbeta;
  const Eigen::Vector3d up(-std::sin(b.kappa), 0.0, std::cos(b.kappa));
  const Eigen::Vector3d f_f = b.g * FrameZ(beta, FrameY(b.epsilon, FrameX(alpha, up)));
  // exp(−[ϑ]ₓ) is the active rotation by −ϑ.
  return Active(-b.vartheta) * (b.Q * f_f);
}

// Readings f̃ = (I + Γ) f_z + Δf⁰ (no noise), Γ_pp by the sign of (f_z)_p.
inline Eigen::Vector3d Reading(const Block& b, double alpha_reading, double beta_reading) {
  const Eigen::Vector3d f = TrueForce(b, alpha_reading, beta_reading);
  Eigen::Matrix3d G = b.gamma_off;
  for (int p = 0; p < 3; ++p) G(p, p) = f(p) > 0 ? b.gamma_plus(p) : b.gamma_minus(p);
  return f + G * f + b.bias;
}

// The 18 targets in estimator::Targets() order (kappa, dalpha_minus_alpha_star,
// epsilon, U11±, U22±, U33±, Gamma21, Gamma31, Gamma32, theta3, theta2,
// theta1, w1..w3), exact, for a block whose Γ has the convention's structure
// (lower-triangular for A1, symmetric for A2; either way Γ21 = gamma_off(1,0)):
// U_pp± = (g/ĝ)(1 + Γ_pp±) − 1, Γ′ = (g/ĝ)Γ, θ the rotation vector with
// exp(−[θ]ₓ) = exp(−[ϑ]ₓ)·exp(Δβ[Qe₃]ₓ), w = Δf⁰/ĝ.
inline Eigen::Matrix<double, 18, 1> Targets(const Block& b) {
  Eigen::Matrix<double, 18, 1> t;
  const double k = b.g / b.g_model;
  // exp(−[ϑ]ₓ) = active by −ϑ; exp(Δβ[Qe₃]ₓ) = active by +Δβ·Qe₃.
  const Eigen::Quaterniond composite = Active(-b.vartheta) * Active(b.dbeta * b.Q.col(2));
  const Eigen::Vector3d theta = -Log(composite);
  t << b.kappa, b.dalpha - b.alpha_star, b.epsilon,                         //
      k * (1 + b.gamma_plus(0)) - 1, k * (1 + b.gamma_minus(0)) - 1,        //
      k * (1 + b.gamma_plus(1)) - 1, k * (1 + b.gamma_minus(1)) - 1,        //
      k * (1 + b.gamma_plus(2)) - 1, k * (1 + b.gamma_minus(2)) - 1,        //
      k * b.gamma_off(1, 0), k * b.gamma_off(2, 0), k * b.gamma_off(2, 1),  //
      theta(2), theta(1), theta(0),                                         //
      b.bias(0) / b.g_model, b.bias(1) / b.g_model, b.bias(2) / b.g_model;
  return t;
}

// A random block and stand with every error inside the given bounds: stand
// errors and the mounting rotation θ up to `angle` (θ per component, via ϑ
// with Δβ up to angle/2), |Γ_pp±| up to `scale` (asymmetry up to
// `asymmetry`), misalignments up to `misalignment`, biases up to `bias` g.
struct Draw {
  double angle = 4e-3, scale = 4e-3, asymmetry = 1e-3, misalignment = 4e-3, bias = 0.01;
  bool symmetric = false;  // A2's structure; else lower-triangular (A1)
  bool random_q = false;
  double g_error = 6e-4;  // |ĝ/g − 1| up to this
};
inline Block RandomBlock(std::mt19937_64& rng, const Draw& d) {
  std::uniform_real_distribution<double> u(-1, 1);
  Block b;
  b.kappa = d.angle * u(rng);
  b.epsilon = d.angle * u(rng);
  // Δα − α* within the bound; each on its own larger.
  const double nu = d.angle * u(rng);
  b.alpha_star = 0.5 * d.angle * u(rng);
  b.dalpha = nu + b.alpha_star;
  if (d.random_q) {
    const Eigen::Vector3d axis(u(rng), u(rng), u(rng));
    b.Q = Eigen::AngleAxisd(3.14159 * u(rng), axis.normalized()).toRotationMatrix();
  }
  b.dbeta = 0.5 * d.angle * u(rng);
  // θ ≈ ϑ − Δβ Q e₃ within ±angle per component (0.9 leaves room for the second order).
  const Eigen::Vector3d theta(0.9 * d.angle * u(rng), 0.9 * d.angle * u(rng), 0.9 * d.angle * u(rng));
  b.vartheta = theta + b.dbeta * b.Q.col(2);
  for (int p = 0; p < 3; ++p) {
    b.gamma_plus(p) = d.scale * u(rng);
    b.gamma_minus(p) = std::clamp(b.gamma_plus(p) + d.asymmetry * u(rng), -d.scale, d.scale);
    b.bias(p) = d.bias * 9.81 * u(rng);
  }
  b.gamma_off(1, 0) = d.misalignment * u(rng);
  b.gamma_off(2, 0) = d.misalignment * u(rng);
  b.gamma_off(2, 1) = d.misalignment * u(rng);
  if (d.symmetric) {
    b.gamma_off(0, 1) = b.gamma_off(1, 0);
    b.gamma_off(0, 2) = b.gamma_off(2, 0);
    b.gamma_off(1, 2) = b.gamma_off(2, 1);
  }
  b.g = 9.81;
  b.g_model = 9.81 * (1 + d.g_error * u(rng));
  return b;
}

// Several blocks on one fixture (docs/estimator.md, "Several blocks"): one
// stand (κ, α*, ε, Δα, Δβ, g, ĝ of the first draw) shared by `mountings.size()`
// blocks, each drawn on its own with its nominal mounting Q. θ stays within
// the draw's bound for every block: ϑ is re-based on the shared Δβ.
inline std::vector<Block> RandomFixture(std::mt19937_64& rng, const Draw& d,
                                        const std::vector<Eigen::Matrix3d>& mountings) {
  std::vector<Block> out;
  for (const Eigen::Matrix3d& Q : mountings) {
    Draw own = d;
    own.random_q = false;
    Block b = RandomBlock(rng, own);
    const Eigen::Vector3d theta = b.vartheta - b.dbeta * b.Q.col(2);  // as drawn, Q = I
    b.Q = Q;
    if (!out.empty()) {
      const Block& stand = out.front();
      b.kappa = stand.kappa;
      b.alpha_star = stand.alpha_star;
      b.epsilon = stand.epsilon;
      b.dalpha = stand.dalpha;
      b.dbeta = stand.dbeta;
      b.g = stand.g;
      b.g_model = stand.g_model;
    }
    b.vartheta = theta + b.dbeta * b.Q.col(2);
    out.push_back(b);
  }
  return out;
}

}  // namespace standcal::reference
