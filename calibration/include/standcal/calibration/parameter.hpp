#pragma once
// One estimated parameter as a calibration carries it, and the 18 parameters
// a run estimates (MODEL.md §3, docs/estimator.md), in the estimator's target
// names (estimator::Targets) and order. The names are spelled out here rather
// than taken from the estimator so that this library does not pull in the
// solvers; a test checks that the two lists agree.
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace standcal::calibration {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The a-posteriori interval of a parameter: the values consistent with this
// run's measurements, centre `estimate`, half-width `half_width` (same unit as
// the parameter). Not every estimator gives one.
struct Interval {
  double estimate = kNaN;
  double half_width = kNaN;
};

struct ParameterValue {
  std::string name;  // estimator target name: U11_plus, Gamma21, w1, theta3, kappa, …
  std::string unit;  // "1" (dimensionless), "g" (fraction of ĝ) or "rad"
  double estimate = kNaN;
  double guaranteed_error = kNaN;  // worst-case |estimate − true value|, in `unit`
  std::optional<Interval> a_posteriori;
};

// What a parameter describes. Scale factors, misalignments and biases are the
// block's model (they make the compensation); mounting angles say how the block
// sat on the stand and the stand errors describe the stand: both are recorded
// with the calibration but do not enter the compensation.
enum class ParameterRole { kScaleFactor, kMisalignment, kBias, kMounting, kStand };
const char* ToString(ParameterRole role);  // "scale factor", …
inline bool IsBlockParameter(ParameterRole r) {
  return r == ParameterRole::kScaleFactor || r == ParameterRole::kMisalignment || r == ParameterRole::kBias;
}

struct ParameterSpec {
  const char* name;
  const char* unit;
  ParameterRole role;
  // 0-based place in the block's model: scale factors (axis, axis) and bias
  // (axis, −1); misalignment Γ_pj (p, j), p > j (A2: also (j, p)); else −1.
  int row;
  int column;
  bool positive_input;  // scale factors: the ⁺ (true) or ⁻ (false) one
};

// The 18 parameters in the estimator's table order (kappa, …, w3).
const std::vector<ParameterSpec>& ParameterSpecs();
// nullptr for a name that is not one of them.
const ParameterSpec* FindParameterSpec(const std::string& name);

}  // namespace standcal::calibration
