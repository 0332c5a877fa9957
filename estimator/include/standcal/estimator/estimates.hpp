#pragma once
// From averaged readings to estimates with guaranteed error bounds.
//
//  * z (MODEL.md §2) from averaged readings and measured angles;
//  * the plan's optimal estimators applied to z, with weights recomputed for
//    the angles actually reached (MODEL.md §6, the paper's §4: re-solve the
//    18×18 system on a full support, otherwise compensate across targets with
//    l̂ = A Ã⁻¹ ŷ, the paper's (4.2));
//  * an ordinary least-squares fit of all 18 parameters on the same data, with
//    its own worst-case error for the same σ, for comparison;
//  * a coarse calibration (MODEL.md §7, paper §5): scale factors and biases
//    from a nonlinear fit (Ipopt), used to correct the readings first when
//    scale errors are too large for the linear model.
#include <optional>
#include <string>
#include <vector>

#include "standcal/estimator/plan.hpp"

namespace standcal::estimator {

// z = (f̄ − ĝ Q m(α̃, β̃)) / ĝ for averaged readings f̄ in the units of ĝ.
Eigen::Vector3d MeasurementZ(const Eigen::Vector3d& mean_reading, double g_model,
                             const Eigen::Matrix3d& Q, double alpha_deg, double beta_deg);

// One plan position as measured: the angles the encoders read (averaged) and
// the averaged readings of the three accelerometers, in the units of ĝ.
struct PositionMeasurement {
  int plan_index = -1;  // index into Plan::positions
  double alpha_deg = 0, beta_deg = 0;
  Eigen::Vector3d mean_reading = Eigen::Vector3d::Zero();
};

struct CoarseOptions {
  // Coarse calibration is applied when a fitted scale factor differs from 1 by
  // more than this (the linearisation's second-order terms, ~Γ², would exceed
  // a few σ), or when `force` is set.
  double scale_threshold = 2e-3;
  bool force = false;
  bool enabled = true;
  std::string Validate() const;
};

struct CoarseCalibration {
  bool fitted = false;
  bool needed = false;  // the fit's scale errors exceed the threshold → applied
  std::string message;
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();  // s_p: reading ≈ s_p·input + b_p
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();   // b_p, units of ĝ·(reading units)
  double rms_residual = 0;                          // of |f|/ĝ − 1 after the fit
  // The corrected reading S⁻¹(f̄ − b).
  Eigen::Vector3d Correct(const Eigen::Vector3d& reading) const;
};

// Fits s, b minimising Σ_i (|S⁻¹(f̄_i − b)|² − ĝ²)² with Ipopt. The modulus of
// the specific force does not depend on the stand's angle errors or on small
// rotations, so the fit is robust exactly when the linear model is not.
CoarseCalibration FitCoarseCalibration(const std::vector<PositionMeasurement>& positions,
                                       double g_model, const CoarseOptions& options);

struct EstimationOptions {
  double g_model = 1.0;            // ĝ in the readings' units (1 when readings are in g)
  std::optional<double> sigma;     // |ρ| bound, fractions of ĝ
  CoarseOptions coarse;
  std::string Validate() const;
};

struct ParameterEstimate {
  std::string name;
  std::string unit;
  double estimate = 0;
  double guaranteed_error_sigma = 0;          // Σ|w̃| at the reached angles, units of σ
  std::optional<double> guaranteed_error;     // σ·Σ|w̃|, physical units
  double planned_guaranteed_error_sigma = 0;  // Σ|w| of the plan (planned angles)
  std::string recompute_method;               // "exact-support" | "compensated" | "as-planned"
  double least_squares_estimate = 0;
  double least_squares_error_sigma = 0;       // Σ|c| of the LS estimator's weights
  int points = 0;                             // non-zero weights of the final estimator
};

struct EstimationSummary {
  bool ok = false;
  std::string message;
  int positions_used = 0;
  int targets = 0;
  bool coarse_applied = false;
  double max_error_change = 0;  // max relative change of Σ|w| from plan to reached angles
  std::string BriefReport() const;
};

struct EstimationResult {
  std::vector<ParameterEstimate> parameters;
  CoarseCalibration coarse;
  EstimationSummary summary;
};

// `positions` must cover every plan position that some target uses (matched by
// plan_index). Errors (missing position, singular systems) are reported in the
// summary, not thrown.
EstimationResult EstimateFromMeasurements(const Plan& plan,
                                          const std::vector<PositionMeasurement>& positions,
                                          const EstimationOptions& options);

// Which measured position is most likely wrong? For each position k (its
// three rows F_k, z_k of the linear model z = F x + ρ, MODEL.md §3), the
// deletion residual d_k = z_k − F_k x̂₍₋ₖ₎, where x̂₍₋ₖ₎ is the least-squares
// fit to all the *other* positions, computed without refitting as
// d_k = (I − H_kk)⁻¹ r_k (r = z − F x̂ of the full fit, H_kk = F_k (FᵀF)⁻¹ F_kᵀ).
// A bias at a position the estimators lean on (an optimal plan's support
// point, H_kk near I) hardly shows in its own residual — the fit follows it
// and the other positions' residuals grow — but it does in its deletion
// residual. Returns max_i |d_k,i| per position, in the units of z; NaN for a
// position the others cannot predict (I − H_kk singular) or when the
// positions do not determine x (FᵀF singular).
std::vector<double> DeletionResiduals(const std::vector<Eigen::Matrix<double, 3, kNumParameters>>& F,
                                      const std::vector<Eigen::Vector3d>& z);

}  // namespace standcal::estimator
