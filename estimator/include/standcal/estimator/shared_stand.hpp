#pragma once
// The stand's errors seen by several blocks on one fixture (docs/estimator.md,
// "Several blocks"). Every block's readings follow MODEL.md §3 with its own
// mounting, so each block's estimation gives the stand's three errors
// (κ, Δα − α*, ε) with its own guaranteed interval. Each interval holds the
// truth when that block's assumptions hold, so their intersection does too:
// its centre is the stand's estimate and its half-width, at most the
// narrowest block's, its guaranteed error. An empty intersection proves some
// block's assumptions false (σ, the bounds, a reading): the stand's errors
// are then not reported as known.
#include <optional>
#include <string>
#include <vector>

#include "standcal/estimator/estimates.hpp"

namespace standcal::estimator {

// One block's estimate of one stand error: the interval estimate ± error.
struct BlockInterval {
  std::string block;  // the block's serial, for messages
  double estimate = 0;
  double error = 0;  // guaranteed half-width, ≥ 0
};

struct SharedStandError {
  std::string name;  // the target's name (Targets(): kappa, dalpha_minus_alpha_star, epsilon)
  std::string unit;
  bool consistent = false;  // the blocks' intervals have a common point
  double estimate = 0;      // the centre of the intersection (when consistent)
  double error = 0;         // its half-width: guaranteed
  std::string narrowest;    // the block with the narrowest own interval
  double narrowest_error = 0;
  std::vector<BlockInterval> blocks;  // each block's own, in the blocks' order
  std::string problem;                // why not consistent ("" when it is)
};

// The intersection of intervals; `name` and `unit` are copied. At least one
// interval; a negative or non-finite width is refused as not consistent.
SharedStandError IntersectIntervals(const std::string& name, const std::string& unit,
                                    const std::vector<BlockInterval>& intervals);

// The three stand errors from every block's estimation (their a-priori
// guaranteed errors; a parameter without one is skipped, and a stand error
// no block bounds is reported not consistent with that reason). `serials`
// names the blocks, in the same order as `results`.
std::vector<SharedStandError> CombineStandErrors(const std::vector<std::string>& serials,
                                                 const std::vector<EstimationResult>& results);

}  // namespace standcal::estimator
