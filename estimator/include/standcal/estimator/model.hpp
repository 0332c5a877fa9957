#pragma once
// The linearised measurement model of the seed paper, as restated in
// shared/spec/MODEL.md §1–3: the 18-component extended parameter vector x̄
// with sign-dependent scale factors, the regressor f̄_p(α, β) of each
// accelerometer group p, and the 18 targets l = aᵀx̄ of conventions A1 / A2.
//
// Angles are radians in this header's functions unless a name says _deg.
// Groups are 0-based in code (0, 1, 2) and 1-based in files and messages.
// Parameter indices are 0-based in code and 1-based in files (as in MODEL.md).
#include <Eigen/Dense>

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace standcal::estimator {

inline constexpr int kNumParameters = 18;
using Vector18 = Eigen::Matrix<double, kNumParameters, 1>;
using Matrix18 = Eigen::Matrix<double, kNumParameters, kNumParameters>;

enum class Convention { kA1, kA2 };
const char* ToString(Convention c);
std::optional<Convention> ConventionFromString(const std::string& s);

// Names of the components of x̄ (MODEL.md §3), 0-based index.
const std::array<const char*, kNumParameters>& ParameterNames();

// 0-based index of U_pj in x̄ for p != j (p, j 0-based); diagonal entries use
// ScaleIndex. Layout: U stored column by column, diagonal split into ±.
int OffDiagonalIndex(int p, int j);
int ScaleIndex(int p, bool positive_input);
inline int BiasIndex(int p) { return 15 + p; }

// m(α, β) = (sin α sin β, sin α cos β, cos α): nominal normalised specific force in frame f.
Eigen::Vector3d NominalForce(double alpha, double beta);
// H(α, β) = [h_κ, h_2, h_ε] (MODEL.md §2), signs matching the paper's tables.
Eigen::Matrix3d StandErrorMatrix(double alpha, double beta);

// The regressor f̄_p(α, β) for group p under mounting Q (x_z = Q x_f), MODEL.md §3.
// The diagonal scale-factor place is chosen by the sign of M_p = (Q m)_p; when
// M_p == 0 (never the case at an admissible point) the ⁺ place is used.
Vector18 Regressor(const Eigen::Matrix3d& Q, double alpha, double beta, int group);
// All three regressors as rows (3×18).
Eigen::Matrix<double, 3, kNumParameters> Regressors(const Eigen::Matrix3d& Q, double alpha, double beta);

// Rotation matrix from three angles (radians), Q = Rz(c)·Ry(b)·Rx(a) with the
// frame-rotation convention of MODEL.md §8 (coordinates in the rotated frame).
Eigen::Matrix3d FrameRotationX(double t);
Eigen::Matrix3d FrameRotationY(double t);
Eigen::Matrix3d FrameRotationZ(double t);
Eigen::Matrix3d MountingFromAngles(double a, double b, double c);
// Checks orthonormality (QᵀQ = I to tol, det = +1); returns an error message or "".
std::string ValidateRotation(const Eigen::Matrix3d& Q, double tol = 1e-6);

// A target l = aᵀx̄ (MODEL.md §3) with its physical unit.
struct Target {
  std::string name;
  Vector18 a = Vector18::Zero();
  std::string unit;         // "rad", "1" (dimensionless) or "g"
  std::string description;  // one line for people
};
// The 18 targets of a convention, in the paper's table order.
std::vector<Target> Targets(Convention convention);

}  // namespace standcal::estimator
