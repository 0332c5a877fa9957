#pragma once
// Plausibility of one dwell before it may enter the estimation
// (docs/daemon.md §1, Plausibility). The per-position checks (position_checks.hpp) ask
// whether the data are stable; these ask whether they can be an
// accelerometer's at all:
//  * a spread not above checks.accel_spread_min, or one value repeated for
//    more than checks.accel_constant_max_fraction of the dwell in a row: a
//    frozen or saturated channel (a real accelerometer always shows noise);
//  * a sample at checks.accel_abs_max: at the converter's limit;
//  * σ smaller than checks.sigma_coverage standard errors of a mean: the
//    dwell's own white noise already breaks "every reading within σ" (a run
//    whose σ is below its noise can find its data consistent by chance and
//    report intervals that miss the truth: docs/estimator.md §Monte Carlo);
//  * each mean against ĝ·M_p, and |f̄| against ĝ, within what the a-priori
//    bounds (bounds.v_max, u_max, scale_max, misalignment_max, bias_max) allow.
// Pure computation; every failure is a line naming the quantity, its value
// and the limit.
#include <string>
#include <vector>

#include "standcal/checks/position_checks.hpp"
#include "standcal/estimator/plan.hpp"

namespace standcal::checks {

struct PlausibilityLimits {
  double g_model = 9.80665;  // ĝ in the block's unit
  Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();
  estimator::SignBounds bounds;
  estimator::EnvelopeBounds envelope;
  double spread_min = 0;
  double constant_max_fraction = 0.25;
  double abs_max = kNaN;  // NaN: no converter limit known
  double sigma = kNaN;    // the run's σ (fractions of ĝ); NaN: not checked
  double sigma_coverage = 3;
};

// The limits of a configuration (plan bounds, run.g_model, checks.*).
PlausibilityLimits MakePlausibilityLimits(const estimator::PlanOptions& plan, double g_model,
                                          const settings::CheckOptions& checks);

// "" lines: none failed. `check` must be CheckPosition's result for `series`.
std::vector<std::string> CheckPlausibility(const PositionSeries& series, const PositionCheckResult& check,
                                           const PlausibilityLimits& limits);

}  // namespace standcal::checks
