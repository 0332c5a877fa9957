#pragma once
// The dwell of an accuracy-driven run, optimised continuously (docs/estimator.md
// §Accuracy-driven runs): for one plan, the shortest dwell within what every
// position allows whose σ(T) lets every target's predicted guaranteed error
// (σ·Σ|w| + remainder, estimator/predicted_errors.hpp) meet what is asked. A
// plan's bench time grows with its dwell, so that dwell is the plan's least
// bench time. Pure: σ(T) comes from the caller (the run: the characterised
// noise, checks/noise_characterisation.hpp).
#include <functional>
#include <optional>
#include <vector>

#include "standcal/estimator/motion.hpp"
#include "standcal/estimator/plan.hpp"
#include "standcal/planning/accuracy_choice.hpp"

namespace standcal::planning {

// σ(T) for a dwell of `dwell_s` over a run of `horizon_s` stand seconds; NaN
// or +inf where none can be derived (a dwell the characterisation cannot
// average twice).
using SigmaOfDwell = std::function<double(double dwell_s, double horizon_s)>;

struct DwellRange {
  double min_s = 0, max_s = 0;  // AccuracyOptions::min_dwell_s, max_dwell_s
  double rate_hz = 0;           // the block's sample rate: dwells are whole samples (≤ 0: any real)
  std::vector<double> also;     // dwells always tried (the ladder): the result is never beyond the first that meets
};

// The candidate of `plan` (whose run_time is set) at `dwell_s`: bench time =
// the plan's predicted run time at that dwell + characterisation_s; σ from
// sigma_of with that run time as horizon; the predicted errors at σ.
AccuracyCandidate MakeAccuracyCandidate(const estimator::Plan& plan, double tolerance,
                                        const estimator::MotionOptions& motion, double dwell_s,
                                        const SigmaOfDwell& sigma_of, double characterisation_s);

// Whether every requirement is met by `c`'s predicted errors (a target the
// candidate does not predict misses).
bool MeetsRequirements(const AccuracyCandidate& c, const std::vector<AccuracyRequirement>& requirements);

// The largest σ at which the plan's predicted errors meet every requirement,
// to a relative 1e-9 (bisection: every prediction grows with σ); 0 when none
// (a remainder alone beyond a requirement, a target the plan does not have).
double LargestFeasibleSigma(const estimator::Plan& plan, const std::vector<AccuracyRequirement>& requirements);

// The candidate at the plan's shortest dwell in range meeting every
// requirement (shortest_dwell set): a scan in steps of 1 % from min_s (and the
// `also` dwells), then a bisection to the sample between the last dwell that
// misses and the first that meets. Every dwell it returns was evaluated and
// meets; none below it within the scan's last step does. nullopt when no
// dwell in range meets.
std::optional<AccuracyCandidate> ShortestDwellCandidate(const estimator::Plan& plan, double tolerance,
                                                        const estimator::MotionOptions& motion,
                                                        const std::vector<AccuracyRequirement>& requirements,
                                                        const DwellRange& range, const SigmaOfDwell& sigma_of,
                                                        double characterisation_s);

}  // namespace standcal::planning
