#pragma once
// The estimation-and-consistency step of a run, shared by the run loop and
// `standcal report`: from the stored positions to the estimates, the
// residuals and the consistency check, computed once. The report only
// writes files from it (run_report.hpp).
//
// The seam: EstimateRun is the one function the run loop and the report
// call. What is inside — the estimator call (EstimateFromMeasurements), the
// residuals z − F x̂ and the consistency test (ConsistencyResult) — may be
// replaced (an iterated fine stage on the exact model, another consistency
// test, a-posteriori intervals) without touching either caller, as long as
// RunEstimation keeps saying: the estimates, per-position residuals for the
// report, and whether the data are consistent with sigma plus which
// position to measure again when they are not.
#include <array>
#include <set>
#include <string>
#include <vector>

#include "standcal/daemon/daemon_config.hpp"
#include "standcal/daemon/run_store.hpp"
#include "standcal/estimator/estimates.hpp"
#include "standcal/estimator/plan.hpp"

namespace standcal::daemon {

// z − F x̂ of one stored position (fractions of ĝ, per accelerometer group).
struct PositionResidual {
  int index = 0;  // planned position (0-based)
  std::array<double, kNumAccelerometers> residual{kNaN, kNaN, kNaN};
};

// Today's test (docs/daemon.md §6.5): the guaranteed bounds hold only if
// every averaged measurement is within σ of the model; then each residual
// obeys |rᵢ| ≤ σ + Σⱼ |(F A⁻¹)ᵢⱼ|·guaranteed_errorⱼ. A larger one falsifies it.
struct ConsistencyResult {
  bool checked = false;    // the test could be made (sigma, no coarse calibration, bounds known)
  double worst_ratio = 0;  // largest |residual| / allowed; > 1 falsifies sigma
  std::string worst;       // where, for the message
  int worst_index = -1;    // its planned position (0-based)
  // The position to measure again: the largest deletion residual
  // (estimator::DeletionResiduals) among those not excluded; the largest
  // residual is often not where the error is.
  int suspect_index = -1;
  double suspect_deletion_residual = 0;  // in units of sigma
  bool consistent() const { return !checked || worst_ratio <= 1 + 1e-9; }
  // "" when consistent, else why the estimates cannot be trusted.
  std::string Problem(double sigma) const;
};

struct RunEstimation {
  bool all_measured = false;  // every planned position has a passing measurement
  // Why there are no estimates (""): a position not in the plan, not every
  // position measured, or the estimator's own message.
  std::string message;
  estimator::EstimationResult result;  // result.summary.ok when estimated
  std::vector<PositionResidual> residuals;  // of the completed positions, when estimated without coarse calibration
  ConsistencyResult consistency;
  bool ok() const { return message.empty() && result.summary.ok; }
};

// `completed`: RunStore::CompletedPositions(); `planned_count`: the run's
// planned positions; `not_suspects`: positions already measured again for
// consistency (they are not chosen again).
RunEstimation EstimateRun(const DaemonConfig& config, const estimator::Plan& plan,
                          const std::vector<MeasuredPosition>& completed, size_t planned_count,
                          const std::set<int>& not_suspects = {});

}  // namespace standcal::daemon
