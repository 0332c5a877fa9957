#include "standcal/estimator/model.hpp"

#include <cmath>

namespace standcal::estimator {

const char* ToString(Convention c) { return c == Convention::kA1 ? "A1" : "A2"; }

std::optional<Convention> ConventionFromString(const std::string& s) {
  if (s == "A1") return Convention::kA1;
  if (s == "A2") return Convention::kA2;
  return std::nullopt;
}

const std::array<const char*, kNumParameters>& ParameterNames() {
  static const std::array<const char*, kNumParameters> names = {"kappa",     "dalpha_minus_alpha_star",
                                                                "epsilon",   "U11_plus",
                                                                "U11_minus", "U21",
                                                                "U31",       "U12",
                                                                "U22_plus",  "U22_minus",
                                                                "U32",       "U13",
                                                                "U23",       "U33_plus",
                                                                "U33_minus", "w1",
                                                                "w2",        "w3"};
  return names;
}

// MODEL.md §3 layout: U column by column; (p, j) 0-based.
int OffDiagonalIndex(int p, int j) {
  static const int index[3][3] = {{-1, 7, 11}, {5, -1, 12}, {6, 10, -1}};
  return index[p][j];
}

int ScaleIndex(int p, bool positive_input) {
  static const int plus[3] = {3, 8, 13};
  return plus[p] + (positive_input ? 0 : 1);
}

Eigen::Vector3d NominalForce(double alpha, double beta) {
  return {std::sin(alpha) * std::sin(beta), std::sin(alpha) * std::cos(beta), std::cos(alpha)};
}

Eigen::Matrix3d StandErrorMatrix(double alpha, double beta) {
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  const double cb = std::cos(beta), sb = std::sin(beta);
  Eigen::Matrix3d H;
  // columns h_κ, h_2 = −∂m/∂α, h_ε (MODEL.md §2, signs as in the paper's tables)
  H.col(0) << -cb, sb, 0;
  H.col(1) << -ca * sb, -ca * cb, sa;
  H.col(2) << -ca * cb, ca * sb, 0;
  return H;
}

Eigen::Matrix<double, 3, kNumParameters> Regressors(const Eigen::Matrix3d& Q, double alpha, double beta) {
  const Eigen::Vector3d M = Q * NominalForce(alpha, beta);
  const Eigen::Matrix3d QH = Q * StandErrorMatrix(alpha, beta);
  Eigen::Matrix<double, 3, kNumParameters> F = Eigen::Matrix<double, 3, kNumParameters>::Zero();
  for (int p = 0; p < 3; ++p) {
    F.block<1, 3>(p, 0) = QH.row(p);
    for (int j = 0; j < 3; ++j) {
      const int idx = (j == p) ? ScaleIndex(p, M(p) >= 0) : OffDiagonalIndex(p, j);
      F(p, idx) = M(j);
    }
    F(p, BiasIndex(p)) = 1.0;
  }
  return F;
}

Vector18 Regressor(const Eigen::Matrix3d& Q, double alpha, double beta, int group) {
  return Regressors(Q, alpha, beta).row(group).transpose();
}

Eigen::Matrix3d FrameRotationX(double t) {
  const double c = std::cos(t), s = std::sin(t);
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, c, s, 0, -s, c;
  return R;
}
Eigen::Matrix3d FrameRotationY(double t) {
  const double c = std::cos(t), s = std::sin(t);
  Eigen::Matrix3d R;
  R << c, 0, -s, 0, 1, 0, s, 0, c;
  return R;
}
Eigen::Matrix3d FrameRotationZ(double t) {
  const double c = std::cos(t), s = std::sin(t);
  Eigen::Matrix3d R;
  R << c, s, 0, -s, c, 0, 0, 0, 1;
  return R;
}

Eigen::Matrix3d MountingFromAngles(double a, double b, double c) {
  return FrameRotationZ(c) * FrameRotationY(b) * FrameRotationX(a);
}

std::string ValidateRotation(const Eigen::Matrix3d& Q, double tol) {
  const double orth = (Q.transpose() * Q - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orth > tol)
    return "not orthonormal: max |QᵀQ − I| = " + std::to_string(orth) + " (allowed " + std::to_string(tol) + ")";
  if (Q.determinant() < 0) return "a reflection (det Q = −1); a rotation needs det Q = +1";
  return "";
}

std::vector<Target> Targets(Convention convention) {
  std::vector<Target> t;
  auto add = [&](const char* name, std::initializer_list<std::pair<int, double>> coeffs, const char* unit,
                 const char* description) {
    Target target;
    target.name = name;
    for (const auto& [index1, c] : coeffs) target.a(index1 - 1) = c;
    target.unit = unit;
    target.description = description;
    t.push_back(std::move(target));
  };
  const bool a1 = convention == Convention::kA1;
  const double h = a1 ? 1.0 : 0.5;
  add("kappa", {{1, 1.0}}, "rad", "tilt of the outer axis from the horizontal");
  add("dalpha_minus_alpha_star", {{2, 1.0}}, "rad", "outer-angle reading error minus inner-axis tilt (Δα − α*)");
  add("epsilon", {{3, 1.0}}, "rad", "non-orthogonality of the inner and outer axes");
  add("U11_plus", {{4, 1.0}}, "1", "scale-factor error of accelerometer 1, positive input");
  add("U11_minus", {{5, 1.0}}, "1", "scale-factor error of accelerometer 1, negative input");
  add("U22_plus", {{9, 1.0}}, "1", "scale-factor error of accelerometer 2, positive input");
  add("U22_minus", {{10, 1.0}}, "1", "scale-factor error of accelerometer 2, negative input");
  add("U33_plus", {{14, 1.0}}, "1", "scale-factor error of accelerometer 3, positive input");
  add("U33_minus", {{15, 1.0}}, "1", "scale-factor error of accelerometer 3, negative input");
  add("Gamma21", {{6, h}, {8, h}}, "1", "misalignment Γ21");
  add("Gamma31", {{7, h}, {12, h}}, "1", "misalignment Γ31");
  add("Gamma32", {{11, h}, {13, h}}, "1", "misalignment Γ32");
  if (a1) {
    add("theta3", {{8, 1.0}}, "rad", "mounting angle θ3 (up to Δβ)");
    add("theta2", {{12, -1.0}}, "rad", "mounting angle θ2 (up to Δβ)");
    add("theta1", {{13, 1.0}}, "rad", "mounting angle θ1 (up to Δβ)");
  } else {
    add("theta3", {{8, 0.5}, {6, -0.5}}, "rad", "mounting angle θ3 (up to Δβ)");
    add("theta2", {{7, 0.5}, {12, -0.5}}, "rad", "mounting angle θ2 (up to Δβ)");
    add("theta1", {{13, 0.5}, {11, -0.5}}, "rad", "mounting angle θ1 (up to Δβ)");
  }
  add("w1", {{16, 1.0}}, "g", "bias of accelerometer 1 (fraction of ĝ)");
  add("w2", {{17, 1.0}}, "g", "bias of accelerometer 2 (fraction of ĝ)");
  add("w3", {{18, 1.0}}, "g", "bias of accelerometer 3 (fraction of ĝ)");
  return t;
}

}  // namespace standcal::estimator
