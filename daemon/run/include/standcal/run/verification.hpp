#pragma once
// Verification positions (docs/calibration.md §8): `verify: {positions: N}`
// adds N stand positions after the plan's. They are measured like every
// planned position (same checks, same store, so a resumed run finishes them)
// but no estimator uses them: at each, the run's own calibration
// (standcal::calibration, f = C_s(r − b)) is applied to the averaged reading
// and compared with the specific force the stand says the block felt there
// (ĝ times the direction from the encoder angles and the estimated stand and
// mounting errors, the exact model of MODEL.md §8). A residual outside its
// predicted bound means the calibration cannot be trusted: the run fails.
#include <Eigen/Dense>
#include <string>
#include <utility>
#include <vector>

#include "standcal/config/section.hpp"
#include "standcal/estimator/estimates.hpp"
#include "standcal/estimator/motion.hpp"
#include "standcal/estimator/plan.hpp"
#include "standcal/settings/verify_options.hpp"
#include "standcal/store/run_store.hpp"

namespace standcal::settings {
struct DaemonConfig;
}

namespace standcal::run {

// One verification position's comparison, in the block's reading unit.
struct VerificationPoint {
  int index = 0;                                          // the stored position (0-based; ≥ the plan's positions)
  double alpha_deg = 0, beta_deg = 0;                     // reached (encoder means)
  Eigen::Vector3d compensated = Eigen::Vector3d::Zero();  // C_s(r − b)
  Eigen::Vector3d expected = Eigen::Vector3d::Zero();     // ĝ·u(x̂; α̃, β̃)
  Eigen::Vector3d residual = Eigen::Vector3d::Zero();     // compensated − expected
  Eigen::Vector3d bound = Eigen::Vector3d::Zero();        // per axis
  double residual_norm = 0;
  double bound_norm = 0;
  bool pass = false;
};

struct VerificationResult {
  int expected_positions = 0;  // verification positions of the run
  std::string unit;            // of the readings (block.unit)
  std::vector<VerificationPoint> points;
  std::string error;  // why it could not be evaluated ("" when it was)
  bool active() const { return expected_positions > 0; }
  // Every position evaluated and inside its bound.
  bool pass() const;
  // For the run's failure reason: which positions failed, by how much.
  std::string FailureReason() const;
};

// `verification`: the stored passing measurements of the verification
// positions; `expected_positions`: how many the run has. The calibration is
// built from `result.parameters` with calibration::BuildCalibration and
// applied with calibration::CompensateWithBound; the bound is derived in
// docs/calibration.md §8.
VerificationResult VerifyCalibration(const settings::DaemonConfig& config, const estimator::EstimationResult& result,
                                     const std::vector<store::MeasuredPosition>& verification, int expected_positions);

}  // namespace standcal::run
