#pragma once
// Admissible positions (MODEL.md §4): grid points where the sign of an
// accelerometer's input is known despite the stand and mounting errors, so the
// right sign-dependent scale factor (Γpp⁺ or Γpp⁻) can be put in the regressor.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "standcal/common/result.hpp"
#include "standcal/estimator/model.hpp"

namespace standcal::estimator {

struct GridAxis {
  double start_deg = 0.0;
  double stop_deg = 360.0;
  double step_deg = 1.0;
  // Number of grid values, stop included when it lies on the grid (to 1e-9 of a step).
  int Count() const;
  double Value(int i) const { return start_deg + i * step_deg; }
  [[nodiscard]] Status Validate(const std::string& name) const;
};

// The paper's grid: 1° on [0°, 360°] × [0°, 360°].
struct Grid {
  GridAxis alpha;
  GridAxis beta;
  [[nodiscard]] Status Validate() const;
  long NumPoints() const { return long(alpha.Count()) * beta.Count(); }
};

// Bounds used only to decide admissibility: |v_k| ≤ v_max[k] for the stand
// errors v = (κ, Δα − α*, ε), and |U⁰_pj| ≤ u_max(p, j) for the off-diagonal
// entries of U⁰ = −[θ]ₓ (an antisymmetric matrix, so u_max is symmetric).
struct SignBounds {
  Eigen::Vector3d v_max = Eigen::Vector3d::Zero();
  double u12 = 0.0, u13 = 0.0, u23 = 0.0;
  double u_max(int p, int j) const;
  [[nodiscard]] Status Validate() const;
};

// |M_p| − s_p(α, β) (MODEL.md §4): admissible for group p when it exceeds
// kMinSignMargin (not merely 0: cos 90° is 6e-17 in floating point, and an
// input that is zero up to rounding has no known sign).
inline constexpr double kMinSignMargin = 1e-12;
double SignMargin(const Eigen::Matrix3d& Q, const SignBounds& bounds, double alpha, double beta, int group);

// A (grid point, group) pair. Grid indices, not angles, so angles are always
// recomputed exactly as start + i·step in double precision.
struct Candidate {
  int32_t alpha_index;
  int32_t beta_index;
  int32_t group;  // 0-based
};

struct AdmissibleSet {
  Grid grid;
  Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();
  SignBounds bounds;
  std::vector<Candidate> candidates;  // grid order (α outer, β inner), groups interleaved
  std::array<long, 3> per_group{0, 0, 0};
  double AlphaDeg(const Candidate& c) const { return grid.alpha.Value(c.alpha_index); }
  double BetaDeg(const Candidate& c) const { return grid.beta.Value(c.beta_index); }
  Vector18 RegressorOf(const Candidate& c) const;
};

// All admissible (point, group) pairs of the grid.
AdmissibleSet BuildAdmissibleSet(const Grid& grid, const Eigen::Matrix3d& Q, const SignBounds& bounds);

inline constexpr double kDegToRad = 0.017453292519943295;

}  // namespace standcal::estimator
