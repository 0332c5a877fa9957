#pragma once
// Whole-grid exchange search for the joint plan at tolerance > 0 (internal;
// used by joint_plan.cpp). See joint_exchange.cpp for the method.
#include <cstdint>
#include <string>
#include <vector>

#include "standcal/estimator/admissible.hpp"

namespace standcal::estimator {

struct ExchangeResult {
  std::vector<long> positions;  // smallest within-budget set found (keys α index · nβ + β index)
  int iterations = 0;           // exchange moves made
  long lp_solves = 0;           // warm-started subset LPs
  double seconds = 0;
  std::string status;
};

// Largest grid (admissible candidates) the exchange stores regressors for:
// 18 floats each, 144 MB at the cap. Finer grids skip the stage.
inline constexpr long kExchangeMaxCandidates = 2'000'000;

// From `start`, a set of positions on which every target k has an unbiased
// estimator with Σ|w| ≤ budget[k], look for smaller such sets: drop the
// position whose loss hurts least, then exchange one position of the set for
// one of the whole grid (candidates priced by the violated targets' duals)
// until every target is back within budget; repeat while time is left.
ExchangeResult WholeGridExchange(const AdmissibleSet& set, const std::vector<Vector18>& targets,
                                 const std::vector<double>& budget, const std::vector<long>& start, double seconds);

}  // namespace standcal::estimator
