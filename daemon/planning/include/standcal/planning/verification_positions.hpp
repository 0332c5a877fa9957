#pragma once
// Where the verification positions go (docs/calibration.md §8): `verify:
// {positions: N}` adds N stand positions after the plan's, chosen here; the
// run measures them and compares them with the calibration
// (standcal/run/verification.hpp).
#include <string>
#include <utility>
#include <vector>

#include "standcal/estimator/motion.hpp"
#include "standcal/estimator/plan.hpp"

namespace standcal::planning {

// Every verification direction is at least this far from every plan
// position's and every other verification position's nominal direction.
inline constexpr double kVerificationMinSeparationDeg = 5.0;

struct VerificationPositions {
  std::vector<std::pair<double, double>> positions;  // (α, β) in degrees, in visiting order
  double min_separation_deg = 0;                     // the smallest angle to a plan or other verification direction
  std::string error;                                 // "" when chosen
};

// The rule (deterministic): candidates are the points of the plan's grid (the
// angles the stand is configured to reach); the direction of a point is the
// nominal gravity direction m(α, β) of MODEL.md §1. Greedily, each next
// position is the candidate whose direction is farthest (largest smallest
// angle) from the directions of the plan's positions and of the verification
// positions chosen so far (first in grid order on ties): a farthest-point
// spread over the sphere, away from the plan. An error when a chosen point is
// closer than kVerificationMinSeparationDeg (a grid too coarse, or too many
// positions). Visiting order: nearest neighbour by move time from the plan's
// last position, then improved (estimator::ImproveOrder).
VerificationPositions ChooseVerificationPositions(const estimator::Grid& grid,
                                                  const std::vector<estimator::PlanPosition>& plan, int count,
                                                  const estimator::MotionOptions& motion);

}  // namespace standcal::planning
