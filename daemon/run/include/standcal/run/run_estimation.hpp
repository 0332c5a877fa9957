#pragma once
// The estimation-and-consistency step of a run, shared by the run loop and
// `standcal report`: from the stored positions to the estimates, the
// residuals and the consistency check, computed once. The report only
// writes files from it (run_report.hpp).
//
// EstimateRun is the one function the run loop and the report call. The
// estimator (EstimateFromMeasurements: the exact-model fine stage, the
// consistency test, a-posteriori intervals) does the work; this file turns
// its result into what the run needs: the estimates, per-position residuals
// for the report, whether they can be trusted, and which position to measure
// again when they cannot.
#include <array>
#include <set>
#include <string>
#include <vector>

#include "standcal/estimator/estimates.hpp"
#include "standcal/estimator/plan.hpp"
#include "standcal/run/verification.hpp"
#include "standcal/settings/daemon_config.hpp"
#include "standcal/store/run_store.hpp"

namespace standcal::run {

// z − h(x̂) of one stored position under the exact model (fractions of ĝ,
// per accelerometer group; NaN where the sign of that input is not certain).
struct PositionResidual {
  int index = 0;  // planned position (0-based)
  std::array<double, checks::kNumAccelerometers> residual{checks::kNaN, checks::kNaN, checks::kNaN};
};

// The estimator's verdict on the run's data (docs/estimator.md §Estimates
// from measurements): consistent with σ (the Chebyshev test, σ_min ≤ σ) and
// no assumption contradicted (the envelope, the a-priori bounds, the input
// signs). When not, and a measurement error could explain it (inconsistent
// data, a gross outlier of the coarse fit), which position to measure again.
struct ConsistencyResult {
  bool checked = false;         // the consistency test ran (sigma given, estimates computed)
  double ratio = checks::kNaN;  // sigma_min / sigma
  int measurements = 0;         // measurements tested
  std::string problem;          // "" when the estimates can be trusted
  bool remeasurable = false;    // measuring a position again may cure the problem
  // The position to measure again: among the positions at the Chebyshev
  // maximum (and the coarse fit's outlier), the one the others predict worst
  // (largest deletion residual) not yet measured again.
  int suspect_index = -1;
  double suspect_deletion_residual = 0;  // in units of sigma
  bool consistent() const { return problem.empty(); }
};

struct RunEstimation {
  bool all_measured = false;  // every planned position has a passing measurement
  // Why there are no estimates (""): a position not in the plan, not every
  // position measured, or the estimator's own message.
  std::string message;
  estimator::EstimationResult result;       // result.summary.ok when estimated
  std::vector<PositionResidual> residuals;  // of the completed positions
  ConsistencyResult consistency;
  // The calibration checked on the verification positions (planned positions
  // from the plan's size on); not active when the run has none.
  VerificationResult verification;
  bool ok() const { return message.empty() && result.summary.ok; }
};

// `completed`: RunStore::CompletedPositions(); `planned_count`: the run's
// planned positions (the plan's and the verification positions after them); `not_suspects`: positions already measured
// again for consistency (they are not chosen again).
RunEstimation EstimateRun(const settings::DaemonConfig& config, const estimator::Plan& plan,
                          const std::vector<store::MeasuredPosition>& completed, size_t planned_count,
                          const std::set<int>& not_suspects = {});

}  // namespace standcal::run
