#include "standcal/estimator/shared_stand.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace standcal::estimator {

SharedStandError IntersectIntervals(const std::string& name, const std::string& unit,
                                    const std::vector<BlockInterval>& intervals) {
  SharedStandError out;
  out.name = name;
  out.unit = unit;
  out.blocks = intervals;
  if (intervals.empty()) {
    out.problem = name + ": no block bounds it";
    return out;
  }
  double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
  out.narrowest_error = std::numeric_limits<double>::infinity();
  for (const auto& b : intervals) {
    if (!std::isfinite(b.estimate) || !std::isfinite(b.error) || b.error < 0) {
      out.problem = fmt::format("{}: block {} has no finite interval ({} ± {})", name, b.block, b.estimate, b.error);
      return out;
    }
    lo = std::max(lo, b.estimate - b.error);
    hi = std::min(hi, b.estimate + b.error);
    if (b.error < out.narrowest_error) {
      out.narrowest_error = b.error;
      out.narrowest = b.block;
    }
  }
  if (lo > hi) {
    // Name the pair that does not overlap most, so people know where to look.
    const BlockInterval* a = &intervals.front();
    const BlockInterval* c = &intervals.front();
    for (const auto& b : intervals) {
      if (b.estimate + b.error < a->estimate + a->error) a = &b;
      if (b.estimate - b.error > c->estimate - c->error) c = &b;
    }
    out.problem = fmt::format(
        "{}: the blocks' guaranteed intervals have no common point (block {}: {:.6g} ± {:.3g}, block {}: {:.6g} ± "
        "{:.3g}): some block's data or assumptions (sigma, bounds) are wrong",
        name, a->block, a->estimate, a->error, c->block, c->estimate, c->error);
    return out;
  }
  out.consistent = true;
  out.estimate = 0.5 * (lo + hi);
  out.error = 0.5 * (hi - lo);
  return out;
}

std::vector<SharedStandError> CombineStandErrors(const std::vector<std::string>& serials,
                                                 const std::vector<EstimationResult>& results) {
  const std::vector<Target> targets = Targets(Convention::kA1);
  std::vector<SharedStandError> out;
  for (int k = 0; k < 3; ++k) {  // κ, Δα − α*, ε: the first three of x̄ and of either convention's targets
    const std::string& name = targets[size_t(k)].name;
    std::vector<BlockInterval> intervals;
    std::string unit = targets[size_t(k)].unit;
    for (size_t b = 0; b < results.size(); ++b)
      for (const auto& p : results[b].parameters)
        if (p.name == name && p.guaranteed_error) {
          intervals.push_back(
              {b < serials.size() ? serials[b] : std::to_string(b + 1), p.estimate, *p.guaranteed_error});
          unit = p.unit;
        }
    out.push_back(IntersectIntervals(name, unit, intervals));
  }
  return out;
}

}  // namespace standcal::estimator
