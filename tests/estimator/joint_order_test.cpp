// Move-time ordering: trapezoidal move times, nearest neighbour,
// 2-opt / Or-opt, exact small cases.
#include <catch2/catch.hpp>

#include <algorithm>
#include <numeric>
#include <random>

#include "standcal/estimator/motion.hpp"
#include "standcal/estimator/plan.hpp"

using namespace standcal::estimator;

TEST_CASE("trapezoidal move time against hand-computed values") {
  // v = 20 °/s, a = 40 °/s²: v²/a = 10°.
  CHECK(TrapezoidMoveTime(0, 20, 40) == 0);
  CHECK(TrapezoidMoveTime(30, 20, 40) == Approx(30.0 / 20 + 20.0 / 40));   // 2.0 s, cruise phase
  CHECK(TrapezoidMoveTime(10, 20, 40) == Approx(1.0));                     // the boundary: both formulas
  CHECK(TrapezoidMoveTime(5, 20, 40) == Approx(2 * std::sqrt(5.0 / 40)));  // 0.7071 s, triangular
  CHECK(TrapezoidMoveTime(-30, 20, 40) == Approx(2.0));
  MotionOptions m;  // [20, 30] °/s, [40, 60] °/s²
  // α 30° → 2.0 s; β 30° (v²/a = 15°) → 1 + 0.5 = 1.5 s: the slower axis decides.
  CHECK(MoveTime(m, 0, 0, 30, 30) == Approx(2.0));
  CHECK(MoveTime(m, 0, 0, 0, 90) == Approx(90.0 / 30 + 0.5));
  // Multi-turn encoders: 360° is a full turn away from 0°, not a short cut.
  CHECK(MoveTime(m, 0, 0, 360, 0) == Approx(360.0 / 20 + 0.5));
  const RunTime r = ExpectedRunTime(std::vector<std::pair<double, double>>{{30, 30}, {30, 0}}, m);
  CHECK(r.positions == 2);
  CHECK(r.moves_s == Approx(2.0 + 1.5));
  CHECK(r.total_s == Approx(3.5 + 2 * (m.settle_s + m.dwell_s)));
}

namespace {
CostMatrix RandomCosts(std::mt19937& rng, int n, const MotionOptions& m, std::vector<std::pair<double, double>>& pts) {
  std::uniform_int_distribution<int> deg(0, 360);
  pts.clear();
  for (int i = 0; i < n; ++i) pts.push_back({double(deg(rng)), double(deg(rng))});
  CostMatrix c(n + 1, std::vector<double>(n + 1));
  auto at = [&](int i) { return i == 0 ? std::pair<double, double>{0, 0} : pts[i - 1]; };
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) c[i][j] = MoveTime(m, at(i).first, at(i).second, at(j).first, at(j).second);
  return c;
}
bool IsPermutation(std::vector<int> order, int n) {
  std::sort(order.begin(), order.end());
  std::vector<int> want(n);
  std::iota(want.begin(), want.end(), 1);
  return order == want;
}
}  // namespace

TEST_CASE("2-opt/Or-opt is never worse than nearest neighbour and returns a permutation") {
  std::mt19937 rng(5);
  MotionOptions m;
  std::vector<std::pair<double, double>> pts;
  int strictly_better = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 5 + trial % 30;
    const CostMatrix c = RandomCosts(rng, n, m, pts);
    const auto nn = NearestNeighbourOrder(c);
    const auto improved = ImproveOrder(c, nn);
    const auto best = BestOrder(c, 200);
    REQUIRE(IsPermutation(nn, n));
    REQUIRE(IsPermutation(improved, n));
    REQUIRE(IsPermutation(best, n));
    CHECK(PathCost(c, improved) <= PathCost(c, nn) + 1e-9);
    if (n > 12) CHECK(PathCost(c, best) <= PathCost(c, improved) + 1e-9);
    strictly_better += PathCost(c, improved) < PathCost(c, nn) - 1e-9;
  }
  CHECK(strictly_better > 0);  // the local search does something
}

TEST_CASE("the exact small-case order matches brute force") {
  std::mt19937 rng(9);
  MotionOptions m;
  std::vector<std::pair<double, double>> pts;
  for (int trial = 0; trial < 5; ++trial) {
    const int n = 6;
    const CostMatrix c = RandomCosts(rng, n, m, pts);
    std::vector<int> perm(n);
    std::iota(perm.begin(), perm.end(), 1);
    double brute = 1e300;
    do brute = std::min(brute, PathCost(c, perm));
    while (std::next_permutation(perm.begin(), perm.end()));
    const auto best = BestOrder(c);
    REQUIRE(IsPermutation(best, n));
    CHECK(PathCost(c, best) == Approx(brute).epsilon(1e-12));
    CHECK(PathCost(c, best) <= PathCost(c, ImproveOrder(c, NearestNeighbourOrder(c))) + 1e-9);
  }
}

TEST_CASE("OrderForMoveTime permutes the plan positions and does not lengthen the sorted order") {
  std::mt19937 rng(13);
  std::uniform_int_distribution<int> deg(0, 360);
  std::vector<PlanPosition> ps;
  for (int i = 0; i < 25; ++i) {
    PlanPosition p;
    p.alpha_deg = deg(rng);
    p.beta_deg = deg(rng);
    p.targets = {"t" + std::to_string(i)};
    ps.push_back(p);
  }
  std::sort(ps.begin(), ps.end(), [](const PlanPosition& a, const PlanPosition& b) {
    return a.alpha_deg != b.alpha_deg ? a.alpha_deg < b.alpha_deg : a.beta_deg < b.beta_deg;
  });
  MotionOptions m;
  const auto ordered = OrderForMoveTime(ps, m);
  REQUIRE(ordered.size() == ps.size());
  std::vector<std::string> a, b;
  for (const auto& p : ps) a.push_back(p.targets[0]);
  for (const auto& p : ordered) b.push_back(p.targets[0]);
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  CHECK(a == b);
  CHECK(ExpectedRunTime(ordered, m).moves_s <= ExpectedRunTime(ps, m).moves_s + 1e-9);
}
