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
  int starts = 0;               // starting sets that were within budget
  int iterations = 0;           // exchange moves made
  long lp_solves = 0;           // warm-started subset LPs
  long lp_failures = 0;         // subset LPs given up for numerical trouble (counted as over budget)
  double seconds = 0;
  std::string status;
};

// Largest grid (admissible candidates) the exchange runs on: every move prices
// the whole grid once per member of the set. Finer grids skip the stage.
inline constexpr long kExchangeMaxCandidates = 2'000'000;

// From `starts`, sets of positions on which every target k has an unbiased
// estimator with Σ|w| ≤ budget[k], look for smaller such sets. Descent from
// each start: drop the position whose loss hurts least while every target
// stays within budget. Then walks from the smallest: drop one more, and
// exchange one position of the set for one of the whole grid (candidates
// priced by the violated targets' duals) until every target is back within
// budget; repeat while time is left and, when max_moves > 0, for at most
// max_moves exchange moves (a limit in work, so that the result does not
// depend on the machine's load). Starts not within budget are skipped.
ExchangeResult WholeGridExchange(const AdmissibleSet& set, const std::vector<Vector18>& targets,
                                 const std::vector<double>& budget, const std::vector<std::vector<long>>& starts,
                                 double seconds, int max_moves = 0);

// One block of a shared plan (docs/estimator.md §Several blocks; all on one grid).
struct ExchangeBlock {
  const AdmissibleSet* set = nullptr;
  std::vector<Vector18> targets;
  std::vector<double> budget;
};

// The same search for blocks read at the same positions: within budget when
// every target of every block is (on that block's candidates at the set's
// positions); a grid point priced by the sum over the violated (block, target)
// pairs. One block, grow false: the search above. grow: a start not within
// budget is first grown (adding the best probe) until it is, not skipped.
ExchangeResult WholeGridExchange(const std::vector<ExchangeBlock>& blocks, const std::vector<std::vector<long>>& starts,
                                 double seconds, int max_moves = 0, bool grow = false);

}  // namespace standcal::estimator
