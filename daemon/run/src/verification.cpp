// The verification of a run's calibration on its verification positions:
// see verification.hpp; the bound is derived in docs/calibration.md §8.
#include "standcal/run/verification.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "standcal/calibration/compensation.hpp"
#include "standcal/estimator/measurement_model.hpp"
#include "standcal/run/run_calibration.hpp"
#include "standcal/settings/daemon_config.hpp"

namespace standcal::run {

namespace {

constexpr double kDegToRad = M_PI / 180.0;

// The estimates and their guaranteed errors as target vectors (the order of
// estimator::Targets); false when one is missing or has no bound.
bool TargetVectors(const settings::DaemonConfig& config, const estimator::EstimationResult& result,
                   estimator::Vector18& t, estimator::Vector18& error, std::string& why) {
  const auto targets = estimator::Targets(config.plan.convention);
  for (size_t i = 0; i < targets.size(); ++i) {
    const estimator::ParameterEstimate* found = nullptr;
    for (const auto& e : result.parameters)
      if (e.name == targets[i].name) found = &e;
    if (!found || !found->guaranteed_error || !std::isfinite(*found->guaranteed_error)) {
      why = "the estimate of " + targets[i].name + " has no guaranteed error";
      return false;
    }
    t(Eigen::Index(i)) = found->estimate;
    error(Eigen::Index(i)) = *found->guaranteed_error;
  }
  return true;
}

}  // namespace

bool VerificationResult::pass() const {
  if (!error.empty() || int(points.size()) != expected_positions) return false;
  for (const auto& p : points)
    if (!p.pass) return false;
  return true;
}

std::string VerificationResult::FailureReason() const {
  if (!error.empty()) return "verification: " + error;
  if (int(points.size()) != expected_positions)
    return "verification: " + std::to_string(points.size()) + " of " + std::to_string(expected_positions) +
           " verification positions have a passing measurement";
  std::string failed;
  int n = 0;
  for (const auto& p : points) {
    if (p.pass) continue;
    failed += fmt::format("{}position {}: |residual| {:.3g} {} against its bound {:.3g} ({:.1f}×)", n ? "; " : "",
                          p.index + 1, p.residual_norm, unit, p.bound_norm,
                          p.bound_norm > 0 ? p.residual_norm / p.bound_norm : INFINITY);
    ++n;
  }
  return "verification failed at " + std::to_string(n) + " of " + std::to_string(points.size()) +
         " verification positions (" + failed +
         "): the calibration does not reproduce the stand's specific force within its guaranteed bounds, so it "
         "cannot be trusted";
}

VerificationResult VerifyCalibration(const settings::DaemonConfig& config, const estimator::EstimationResult& result,
                                     const std::vector<store::MeasuredPosition>& verification, int expected_positions) {
  VerificationResult out;
  out.expected_positions = expected_positions;
  out.unit = drivers::ToString(config.block.unit);
  if (expected_positions <= 0) return out;
  estimator::Vector18 t = estimator::Vector18::Zero(), error = estimator::Vector18::Zero();
  if (!TargetVectors(config, result, t, error, out.error)) return out;
  // The run's own calibration, exactly as calibration.yaml will hold it.
  const calibration::CalibrationResult built =
      calibration::BuildCalibration(CalibrationInputForRun(config, store::RunMetadata{}, result.parameters));
  if (!built.ok()) {
    out.error = "no calibration: " + built.error;
    return out;
  }
  const calibration::Calibration& cal = *built.calibration;
  const double g = config.run.g_model;
  const double sigma = config.plan.sigma.value_or(0.0);
  const estimator::ExactMeasurementModel model(config.plan.convention, config.plan.Q);
  // |u(x̂) − u(x)| for every x within the guaranteed errors of x̂ (a unit vector's deviation).
  const double direction_bound = g * estimator::ExactMeasurementModel::InputDeviationBound(error);
  for (const store::MeasuredPosition& m : verification) {
    VerificationPoint p;
    p.index = m.index;
    p.alpha_deg = m.alpha.mean;
    p.beta_deg = m.beta.mean;
    Eigen::Vector3d reading;
    for (int k = 0; k < 3; ++k) reading(k) = m.accel[k].kept.mean;
    const calibration::CompensatedSample c = calibration::CompensateWithBound(cal, reading);
    p.compensated = c.force;
    p.expected = g * model.InputDirection(t, p.alpha_deg * kDegToRad, p.beta_deg * kDegToRad);
    p.residual = p.compensated - p.expected;
    // The compensation's own bound (block parameters) plus the averaged
    // reading's error |ρ| ≤ σ·ĝ carried through C_s, per axis.
    // With the noise n the error ρ obeys ρ ≤ |C_s|(E(|f| + ρ) + e_b) + n, so
    // ρ ≤ ρ_model + (I − |C_s|E)⁻¹ n ≤ ρ_model + n + max(n)·κ/(1 − κ),
    // κ = ‖|C_s|E‖∞ with E's diagonal widened to either sign's scale factor.
    const Eigen::Matrix3d& C = cal.compensation[size_t(c.signs)];
    Eigen::Matrix3d E = cal.block.MatrixError(c.signs);
    for (int k = 0; k < 3; ++k)
      E(k, k) = std::abs(cal.block.scale_plus(k) - cal.block.scale_minus(k)) +
                std::max(cal.block.scale_plus_error(k), cal.block.scale_minus_error(k));
    const double kappa = (C.cwiseAbs() * E).rowwise().sum().maxCoeff();
    Eigen::Vector3d noise;
    for (int k = 0; k < 3; ++k) noise(k) = sigma * g * C.row(k).cwiseAbs().sum();
    const double coupling = kappa < 1 ? noise.maxCoeff() * kappa / (1 - kappa) : INFINITY;
    Eigen::Vector3d force_bound;
    for (int k = 0; k < 3; ++k) force_bound(k) = c.bound(k) + noise(k) + coupling;
    // An axis whose sign the noise makes uncertain (|f_p| ≤ its bound, not
    // already widened by CompensateWithBound) may take the other scale factor:
    // column p of C_s carries |U_pp⁺ − U_pp⁻|·(|f_p| + bound_p) into every
    // axis, amplified by at most 1/(1 − κ). Repeated until no axis is added.
    int uncertain = c.uncertain_sign_axes;
    if (!(kappa < 1)) force_bound.setConstant(INFINITY);  // the series does not close: no bound, no pass
    for (bool added = kappa < 1; added;) {
      added = false;
      for (int q = 0; q < 3; ++q) {
        if ((uncertain >> q) & 1 || std::abs(c.force(q)) > force_bound(q)) continue;
        uncertain |= 1 << q;
        added = true;
        const double spread = std::abs(cal.block.scale_plus(q) - cal.block.scale_minus(q)) *
                              (std::abs(c.force(q)) + force_bound(q)) / (1 - kappa);
        for (int k = 0; k < 3; ++k) force_bound(k) += std::abs(C(k, q)) * spread;
      }
    }
    p.bound = force_bound.array() + direction_bound;
    p.residual_norm = p.residual.norm();
    p.bound_norm = force_bound.norm() + direction_bound;
    p.pass = std::isfinite(p.bound_norm) && p.residual_norm <= p.bound_norm &&
             (p.residual.cwiseAbs().array() <= p.bound.array()).all();
    out.points.push_back(p);
  }
  return out;
}

}  // namespace standcal::run
