#pragma once
// From averaged readings to estimates with guaranteed error bounds
// (docs/estimator.md §Estimates from measurements).
//
//  * a coarse calibration (MODEL.md §7, paper §5): scale factors and biases
//    from the modulus of the readings (Ipopt), the fine stage's starting point;
//  * the fine stage on the exact model (measurement_model.hpp, MODEL.md §8):
//    linearised at the current estimate, the plan's optimal estimators with
//    their weights recomputed for the reached angles and the linearisation
//    (MODEL.md §6, the paper's §4: re-solve the 18×18 system on a full
//    support, otherwise compensate across targets with l̂ = A Ã⁻¹ ŷ, the
//    paper's (4.2)), iterated until the update is negligible;
//  * guaranteed errors σΣ|w̃| plus a rigorous bound on the remainder of the
//    final linearisation;
//  * the exact consistency test (a Chebyshev LP) and a-posteriori intervals
//    (two LPs per target) on every measurement whose input sign is certain;
//  * an ordinary least-squares fit on the same data, with its own worst-case
//    error for the same σ, for comparison.
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "standcal/common/result.hpp"
#include "standcal/estimator/plan.hpp"

namespace standcal::estimator {

// z = (f̄ − ĝ Q m(α̃, β̃)) / ĝ for averaged readings f̄ in the units of ĝ.
Eigen::Vector3d MeasurementZ(const Eigen::Vector3d& mean_reading, double g_model, const Eigen::Matrix3d& Q,
                             double alpha_deg, double beta_deg);

// One plan position as measured: the angles the encoders read (averaged) and
// the averaged readings of the three accelerometers, in the units of ĝ.
struct PositionMeasurement {
  int plan_index = -1;  // index into Plan::positions
  double alpha_deg = 0, beta_deg = 0;
  Eigen::Vector3d mean_reading = Eigen::Vector3d::Zero();
};

struct CoarseOptions {
  // The coarse stage always runs (when enabled and at least 6 positions are
  // measured) and gives the fine stage its starting point. It is reported as
  // "applied" when a fitted scale factor differs from 1 by more than this
  // (the size at which a linearisation about zero would leave second-order
  // terms of a few σ), or when `force` is set.
  double scale_threshold = 2e-3;
  bool force = false;
  bool enabled = true;
  [[nodiscard]] Status Validate() const;
};

struct CoarseCalibration {
  bool fitted = false;
  bool needed = false;  // the fit's scale errors exceed the threshold → applied
  std::string message;
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();  // s_p: reading ≈ s_p·input + b_p
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();   // b_p, units of ĝ·(reading units)
  double rms_residual = 0;                          // of |f|/ĝ − 1 after the fit
  // Per measured position (in the order given), |S⁻¹(f̄ − b)|/ĝ − 1.
  std::vector<double> residuals;
  // A position whose residual is far outside the others' (a gross error the
  // per-position checks missed): index into the positions given, or -1.
  int outlier = -1;
  double outlier_residual = 0;
  // The corrected reading S⁻¹(f̄ − b).
  Eigen::Vector3d Correct(const Eigen::Vector3d& reading) const;
};

// Fits s, b minimising Σ_i (|S⁻¹(f̄_i − b)|² − ĝ²)² with Ipopt. The modulus of
// the specific force does not depend on the stand's angle errors or on small
// rotations, so the fit is robust exactly when the linear model is not.
CoarseCalibration FitCoarseCalibration(const std::vector<PositionMeasurement>& positions, double g_model,
                                       const CoarseOptions& options);

struct FineStageOptions {
  int max_iterations = 30;
  // Iterate until every target's update is below this fraction of the smallest
  // guaranteed error (without sigma: of 1e-9).
  double update_tolerance = 1e-3;
  [[nodiscard]] Status Validate() const;
};

struct EstimationOptions {
  double g_model = 1.0;         // ĝ in the readings' units (1 when readings are in g)
  std::optional<double> sigma;  // |ρ| bound, fractions of ĝ
  CoarseOptions coarse;
  FineStageOptions fine;
  // The a-priori bounds are the plan's (plan.options.bounds, .envelope).
  [[nodiscard]] Status Validate() const;
};

// The interval of a target over every parameter vector that fits the data
// within σ (aposteriori_bounds.hpp), physical units.
struct AposterioriInterval {
  double estimate = 0;    // the centre
  double half_width = 0;  // guaranteed: the truth lies within estimate ± half_width
};

struct ParameterEstimate {
  std::string name;
  std::string unit;
  double estimate = 0;
  // Σ|w̃| at the reached angles and the final linearisation, units of σ.
  double guaranteed_error_sigma = 0;
  // σ·Σ|w̃| + the linearisation remainder (remainder_error), physical units:
  // the a-priori guaranteed error.
  std::optional<double> guaranteed_error;
  double remainder_error = 0;                 // Σ|w̃_i|·(remainder bound of measurement i)
  double planned_guaranteed_error_sigma = 0;  // Σ|w| of the plan (planned angles)
  std::string recompute_method;               // "exact-support" | "compensated" | "as-planned"
  double least_squares_estimate = 0;
  double least_squares_error_sigma = 0;  // Σ|c| of the LS estimator's weights
  int points = 0;                        // non-zero weights of the final estimator
  std::optional<AposterioriInterval> a_posteriori;
};

// The exact consistency test (consistency_test.hpp) on every usable measurement.
struct ConsistencyTest {
  bool checked = false;
  double sigma_min = 0;        // smallest σ some parameter vector fits (a witness)
  double sigma_min_lower = 0;  // its certified lower bound (the LP's dual)
  double ratio = 0;            // sigma_min / σ
  double remainder_max = 0;    // largest remainder bound of a row (units of z)
  int measurements = 0;        // rows tested
  bool consistent = false;     // sigma_min ≤ σ + remainder_max
  // Plan positions of the measurements at the Chebyshev maximum (largest first).
  std::vector<int> active_positions;
  std::string message;
};

struct FineStageReport {
  int iterations = 0;
  bool converged = false;
  double last_update_ratio = 0;    // max |update| / smallest guaranteed error at the last iteration
  double remainder_max = 0;        // largest remainder bound of an estimator measurement (units of z)
  double remainder_max_sigma = 0;  // the same / σ
};

// One measured position's residuals z − h(t̂) and how far the others predict it.
struct PositionResidual {
  int plan_index = -1;
  Eigen::Vector3d residual = Eigen::Vector3d::Constant(std::nan(""));  // NaN: sign of that input not certain
  double deletion_residual_sigma = std::nan("");  // max |z − h| when fitted without it, units of σ
};

struct EstimationSummary {
  bool ok = false;  // estimates computed (see EstimationResult::Trustworthy for whether they can be used)
  std::string message;
  int positions_used = 0;
  int targets = 0;
  bool coarse_applied = false;  // the coarse stage's scale errors exceeded its threshold
  double max_error_change = 0;  // max relative change of Σ|w| from plan to reached angles
  std::string BriefReport() const;
};

struct EstimationResult {
  std::vector<ParameterEstimate> parameters;
  CoarseCalibration coarse;
  int coarse_outlier_position = -1;  // plan index of coarse.outlier, -1 if none
  FineStageReport fine;
  ConsistencyTest consistency;
  std::vector<PositionResidual> residuals;  // every measured position
  // Assumptions the data contradict (envelope, a-priori bounds, input signs);
  // each line says which and by how much. Empty when none.
  std::vector<std::string> violations;
  EstimationSummary summary;
  // Computed, consistent with σ, and inside every assumption: only then do the
  // guaranteed errors hold.
  bool Trustworthy() const { return summary.ok && consistency.consistent && violations.empty(); }
  // Why not Trustworthy(), for people ("" when it is).
  std::string Problem() const;
};

// `positions` must cover every plan position that some target uses (matched by
// plan_index); other measured positions enter the consistency test and the
// a-posteriori intervals. Steps (docs/estimator.md §Estimates from
// measurements): coarse stage (starting point, envelope), the fine stage on
// the exact model iterated to convergence, guaranteed errors with the
// remainder bound, the input signs verified, the consistency LP, the
// a-posteriori LPs, least squares for comparison. Errors (missing position,
// singular systems) are reported in the summary, not thrown.
EstimationResult EstimateFromMeasurements(const Plan& plan, const std::vector<PositionMeasurement>& positions,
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
