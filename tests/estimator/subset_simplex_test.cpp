// The whole-grid exchange's dense subset simplex (estimator/src/subset_simplex.hpp)
// against COIN-OR Clp, the reference path, on random position sets: the same
// optimum when the positions span the target, a certified dual either way,
// and warm starts that agree with cold solves.
#include <catch2/catch.hpp>

#include <algorithm>
#include <random>
#include <set>

#include "standcal/estimator/joint_plan.hpp"
#include "standcal/estimator/plan.hpp"
#include "subset_simplex.hpp"

using namespace standcal::estimator;
using standcal::estimator::internal::SolveSubsetLp;
using standcal::estimator::internal::SubsetBasis;
using standcal::estimator::internal::SubsetLpResult;

namespace {

struct Columns {
  std::vector<double> g;
  std::vector<int> ids;
  std::vector<std::pair<int, int>> points;
};

Columns ColumnsAt(const AdmissibleSet& set, const std::vector<std::pair<int, int>>& points) {
  Columns c;
  c.points = points;
  const std::set<std::pair<int, int>> wanted(points.begin(), points.end());
  for (size_t j = 0; j < set.candidates.size(); ++j) {
    const Candidate& cand = set.candidates[j];
    if (!wanted.count({cand.alpha_index, cand.beta_index})) continue;
    const Vector18 f = set.RegressorOf(cand);
    c.g.insert(c.g.end(), f.data(), f.data() + kNumParameters);
    c.ids.push_back(int(j));
  }
  return c;
}

// The LP's own claims, checked from its output alone: Σ_slots w·column + = a,
// value = Σ c|w|, every offered column and elastic column dual feasible, and
// aᵀλ = value (so λ certifies the optimum by weak duality).
void CheckCertified(const AdmissibleSet& set, const Columns& c, const Vector18& a, double M, const SubsetBasis& b,
                    const SubsetLpResult& r) {
  REQUIRE(r.ok);
  Vector18 sum = Vector18::Zero();
  double value = 0, elastic = 0;
  for (int q = 0; q < kNumParameters; ++q) {
    const int id = b.id[size_t(q)];
    if (id >= 0) {
      REQUIRE(std::count(c.ids.begin(), c.ids.end(), id) == 1);
      sum += r.weight(q) * set.RegressorOf(set.candidates[size_t(id)]);
      value += std::abs(r.weight(q));
    } else {
      sum(-1 - id) += r.weight(q);
      value += M * std::abs(r.weight(q));
      elastic += std::abs(r.weight(q));
    }
  }
  CHECK((sum - a).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(value == Approx(r.value).epsilon(1e-12));
  CHECK(elastic == Approx(r.elastic).margin(1e-12));
  double worst = 0;
  for (int j = 0; j < int(c.ids.size()); ++j)
    worst = std::max(worst, std::abs(Eigen::Map<const Vector18>(c.g.data() + 18 * j).dot(r.lambda)));
  CHECK(worst <= 1 + 1e-9);
  CHECK(r.lambda.cwiseAbs().maxCoeff() <= M * (1 + 1e-9));
  CHECK(a.dot(r.lambda) == Approx(r.value).epsilon(1e-9));
}

}  // namespace

TEST_CASE("subset simplex: the optimum of random position sets matches Clp's, certified by its own dual") {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-0.4, 0.4);
  int spanning = 0, not_spanning = 0;
  for (int setup = 0; setup < 3; ++setup) {
    Grid grid;
    grid.alpha.step_deg = grid.beta.step_deg = setup == 0 ? 10 : setup == 1 ? 12 : 15;
    SignBounds bounds;
    bounds.v_max << 0.005, 0.003, 0.004;
    bounds.u12 = bounds.u13 = bounds.u23 = 0.004;
    const Eigen::Matrix3d Q =
        setup == 0 ? Eigen::Matrix3d::Identity() : MountingFromAngles(angle(rng), angle(rng), angle(rng));
    const AdmissibleSet set = BuildAdmissibleSet(grid, Q, bounds);
    std::vector<std::pair<int, int>> all;
    for (const auto& c : set.candidates) all.push_back({c.alpha_index, c.beta_index});
    std::sort(all.begin(), all.end());
    all.erase(std::unique(all.begin(), all.end()), all.end());
    const auto targets = Targets(setup == 2 ? Convention::kA2 : Convention::kA1);
    SolverOptions clp;
    clp.kind = SolverKind::kClp;
    for (int trial = 0; trial < 12; ++trial) {
      std::shuffle(all.begin(), all.end(), rng);
      const int m = 3 + trial * 2;  // 3 … 25 positions: the smallest cannot span, the largest do
      const std::vector<std::pair<int, int>> points(all.begin(), all.begin() + m);
      const Columns c = ColumnsAt(set, points);
      const std::vector<TargetSolution> ref = MakeSolver(clp)->SolveAll(RestrictToPoints(set, points), targets);
      for (size_t k = 0; k < targets.size(); ++k) {
        INFO("setup " << setup << ", " << m << " positions, " << targets[k].name);
        const double M = 1e3 * 2.2;
        SubsetBasis basis;
        const SubsetLpResult r = SolveSubsetLp(c.g.data(), c.ids.data(), int(c.ids.size()), targets[k].a, M, basis);
        CheckCertified(set, c, targets[k].a, M, basis, r);
        if (r.elastic < 1e-9) {
          ++spanning;
          REQUIRE(ref[k].status == SolveStatus::kOptimal);
          CHECK(r.value == Approx(ref[k].guaranteed_error).epsilon(1e-8));
        } else {
          // The positions cannot represent a: Clp finds no unbiased estimator either.
          ++not_spanning;
          CHECK(ref[k].status != SolveStatus::kOptimal);
        }
      }
    }
  }
  CHECK(spanning > 100);
  CHECK(not_spanning > 20);
}

TEST_CASE("subset simplex: warm starts after removing or adding a position agree with cold solves") {
  Grid grid;
  grid.alpha.step_deg = grid.beta.step_deg = 10;
  SignBounds bounds;
  bounds.v_max << 0.01356, 0, 0;
  bounds.u12 = 0.00408;
  bounds.u13 = bounds.u23 = 0.01764;
  const AdmissibleSet set = BuildAdmissibleSet(grid, Eigen::Matrix3d::Identity(), bounds);
  std::vector<std::pair<int, int>> all;
  for (const auto& c : set.candidates) all.push_back({c.alpha_index, c.beta_index});
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  const auto targets = Targets(Convention::kA1);
  std::mt19937_64 rng(5);
  std::shuffle(all.begin(), all.end(), rng);
  std::vector<std::pair<int, int>> points(all.begin(), all.begin() + 20);
  const double M = 1e3 * 2.2;
  std::vector<SubsetBasis> basis(targets.size());
  for (int step = 0; step < 30; ++step) {
    // Alternately drop a random position and add an unused one.
    if (step % 2 == 0) {
      points.erase(points.begin() + long(rng() % points.size()));
    } else {
      points.push_back(all[20 + size_t(step)]);
    }
    const Columns c = ColumnsAt(set, points);
    for (size_t k = 0; k < targets.size(); ++k) {
      INFO("step " << step << ", " << targets[k].name);
      const SubsetLpResult warm = SolveSubsetLp(c.g.data(), c.ids.data(), int(c.ids.size()), targets[k].a, M, basis[k]);
      CheckCertified(set, c, targets[k].a, M, basis[k], warm);
      SubsetBasis fresh;
      const SubsetLpResult cold = SolveSubsetLp(c.g.data(), c.ids.data(), int(c.ids.size()), targets[k].a, M, fresh);
      REQUIRE(cold.ok);
      CHECK(warm.value == Approx(cold.value).epsilon(1e-9));
    }
  }
}
