// Choosing the verification positions: see verification_positions.hpp (the rule) and
// docs/calibration.md §8.
#include "standcal/planning/verification_positions.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "standcal/estimator/model.hpp"

namespace standcal::planning {

namespace {

constexpr double kDegToRad = M_PI / 180.0;

Eigen::Vector3d Direction(double alpha_deg, double beta_deg) {
  return estimator::NominalForce(alpha_deg * kDegToRad, beta_deg * kDegToRad);
}

// The angle between unit vectors, degrees (atan2 form: accurate near 0 and π).
double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kDegToRad;
}

}  // namespace

VerificationPositions ChooseVerificationPositions(const estimator::Grid& grid,
                                                  const std::vector<estimator::PlanPosition>& plan, int count,
                                                  const estimator::MotionOptions& motion) {
  VerificationPositions out;
  if (count <= 0) return out;
  struct Candidate {
    double alpha_deg, beta_deg;
    Eigen::Vector3d m;
    double nearest_deg;  // to the plan and the verification positions chosen so far
  };
  std::vector<Candidate> candidates;
  const int na = grid.alpha.Count(), nb = grid.beta.Count();
  candidates.reserve(size_t(na) * size_t(nb));
  for (int i = 0; i < na; ++i)
    for (int j = 0; j < nb; ++j) {
      const double a = grid.alpha.Value(i), b = grid.beta.Value(j);
      candidates.push_back({a, b, Direction(a, b), std::numeric_limits<double>::infinity()});
    }
  auto take_in = [&](const Eigen::Vector3d& m) {
    for (Candidate& c : candidates) c.nearest_deg = std::min(c.nearest_deg, AngleDeg(c.m, m));
  };
  for (const auto& p : plan) take_in(Direction(p.alpha_deg, p.beta_deg));
  std::vector<std::pair<double, double>> chosen;
  out.min_separation_deg = std::numeric_limits<double>::infinity();
  for (int k = 0; k < count; ++k) {
    const auto best =
        std::max_element(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) {
          return x.nearest_deg < y.nearest_deg;  // the first of equal maxima wins
        });
    if (best == candidates.end() || best->nearest_deg < kVerificationMinSeparationDeg) {
      out.error = fmt::format(
          "verify.positions: only {} of {} verification positions fit at least {:g}° from every plan "
          "position and from each other on the grid (a finer grid or fewer positions)",
          k, count, kVerificationMinSeparationDeg);
      return out;
    }
    out.min_separation_deg = std::min(out.min_separation_deg, best->nearest_deg);
    chosen.emplace_back(best->alpha_deg, best->beta_deg);
    take_in(best->m);
  }
  // Visiting order: a short path from where the plan ends (node 0).
  const std::pair<double, double> start =
      plan.empty() ? std::pair<double, double>{0.0, 0.0} : std::pair{plan.back().alpha_deg, plan.back().beta_deg};
  const size_t n = chosen.size();
  estimator::CostMatrix cost(n + 1, std::vector<double>(n + 1, 0.0));
  auto at = [&](size_t i) { return i == 0 ? start : chosen[i - 1]; };
  for (size_t i = 0; i <= n; ++i)
    for (size_t j = 0; j <= n; ++j)
      if (i != j) cost[i][j] = estimator::MoveTime(motion, at(i).first, at(i).second, at(j).first, at(j).second);
  for (int node : estimator::ImproveOrder(cost, estimator::NearestNeighbourOrder(cost)))
    out.positions.push_back(chosen[size_t(node) - 1]);
  return out;
}

}  // namespace standcal::planning
