#pragma once
// The calibration of one accelerometer block: where it comes from (metadata),
// every parameter the run estimated, and the block's model in its own frame
// with the compensation that undoes it (MODEL.md §1–3, §8; docs/calibration.md).
//
// The block's model. With f the specific force in the block's frame, scaled so
// that gravity has magnitude ĝ (see NotDetermined), the raw readings r are
//
//     r = (I + Γ_s) f + b,      b = ĝ·w,
//
// where Γ_s has the scale factors U_pp± on its diagonal (⁺ when the input of
// axis p is positive, ⁻ otherwise: s is the sign pattern) and the
// misalignments Γ_pj off it (convention A1: lower triangle only; A2:
// symmetric). So the compensation is
//
//     f = C_s (r − b),          C_s = (I + Γ_s)⁻¹,
//
// s taken from the signs of r − b, axis by axis. 1 + U_pp± is the scale factor
// relative to ĝ, (g/ĝ)(1 + Γ_pp±) in MODEL.md §1's terms: the calibration
// cannot tell a scale-factor error from an error of ĝ.
#include <Eigen/Dense>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "standcal/calibration/parameter.hpp"

namespace standcal::calibration {

inline constexpr const char* kSchema = "standcal-calibration/1";

// Where a calibration comes from. Times are ISO 8601 UTC.
struct CalibrationMetadata {
  std::string block_serial;
  std::string stand;
  std::string run_id;
  std::string run_started_utc;
  std::string run_finished_utc;
  std::string written_utc;  // empty: the time of writing
  std::string software_version;
  std::string config_hash;      // SHA-256 of the run's configuration text
  std::string convention;       // "A1" (Γ lower-triangular) or "A2" (Γ symmetric)
  std::optional<double> sigma;  // the run's bound on |ρ|, fractions of ĝ
  double g_model = kNaN;        // ĝ, in reading_unit
  std::string g_model_source;   // e.g. "run.g_model of the run's configuration"
  std::string reading_unit;     // "m/s2", "g" or "counts": the unit of r, b and f
  // reading_unit per block count: r = counts × counts_scale (1 when reading_unit
  // is counts). Lets raw integer counts be compensated directly.
  double counts_scale = 1;
};

// What the writer needs: the metadata and the 18 estimates, as the estimator
// gives them (names and units of ParameterSpecs, any order).
struct CalibrationInput {
  CalibrationMetadata metadata;
  std::vector<ParameterValue> parameters;
};

// A sign pattern s: bit p (0-based) set when axis p's input is negative.
using SignPattern = int;
inline constexpr int kSignPatterns = 8;
SignPattern SignPatternOf(const Eigen::Vector3d& v);  // v_p < 0 → bit p; 0 counts as +
std::string SignPatternKey(SignPattern s);            // "+-+" for bit 1 only
std::optional<SignPattern> SignPatternFromKey(const std::string& key);

// The block's model in its own frame (fractions of ĝ, dimensionless).
struct BlockModel {
  Eigen::Vector3d scale_plus = Eigen::Vector3d::Zero();   // U_pp⁺
  Eigen::Vector3d scale_minus = Eigen::Vector3d::Zero();  // U_pp⁻
  Eigen::Vector3d scale_plus_error = Eigen::Vector3d::Zero();
  Eigen::Vector3d scale_minus_error = Eigen::Vector3d::Zero();
  Eigen::Matrix3d misalignment = Eigen::Matrix3d::Zero();  // Γ_pj off the diagonal, 0 on it
  Eigen::Matrix3d misalignment_error = Eigen::Matrix3d::Zero();
  Eigen::Vector3d w = Eigen::Vector3d::Zero();  // biases, fractions of ĝ
  Eigen::Vector3d w_error = Eigen::Vector3d::Zero();

  Eigen::Matrix3d Matrix(SignPattern s) const;  // I + Γ_s
  // Element-wise bounds on |(I + Γ_s) − (I + Γ_s)_true| from the guaranteed errors.
  Eigen::Matrix3d MatrixError(SignPattern s) const;
};

struct Calibration {
  CalibrationMetadata metadata;
  std::vector<ParameterValue> parameters;  // the 18, in ParameterSpecs order
  BlockModel block;
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();             // b = ĝ·w, reading_unit
  Eigen::Vector3d bias_error = Eigen::Vector3d::Zero();       // ĝ·(guaranteed error of w)
  std::array<Eigen::Matrix3d, kSignPatterns> compensation{};  // C_s = (I + Γ_s)⁻¹

  const ParameterValue* Find(const std::string& name) const;  // nullptr if absent
  // What this calibration does not determine, one sentence each.
  std::vector<std::string> NotDetermined() const;
  // The block frame the compensated force is expressed in, for the convention.
  std::string FrameDescription() const;
};

struct CalibrationResult {
  std::optional<Calibration> calibration;
  std::string error;  // for people: which parameter or key, what is wrong, what is allowed
  bool ok() const { return calibration.has_value(); }
};

// Checks the input (each of the 18 parameters exactly once with its unit, a
// finite estimate, a finite guaranteed error ≥ 0, a-posteriori half-width ≥ 0;
// convention A1|A2; ĝ > 0; reading unit and counts scale) and derives the
// block's model and the compensation matrices. Never throws.
[[nodiscard]] CalibrationResult BuildCalibration(const CalibrationInput& input);

}  // namespace standcal::calibration
