// Several blocks in one run: one set of stand positions, every block's every
// target unbiased on it and within tolerance of that block's own optimum.
// Checked here with the model's regressor and admissibility directly, not with
// the planner's search or re-solve.
#include <catch2/catch.hpp>

#include <cmath>
#include <set>
#include <utility>

#include "standcal/estimator/multi_block_plan.hpp"
#include "standcal/estimator/plan.hpp"

using namespace standcal;
using namespace standcal::estimator;

namespace {

constexpr double kStep = 30;  // degrees: seconds per case
const MultiBlockOptions kFewSwaps{200, true};

// The demo's bounds (config/demo.yaml) on a coarse grid, the run's quick
// joint search with less work (the suite also runs under ASan).
PlanOptions Options(double step, const Eigen::Matrix3d& Q, double tolerance) {
  PlanOptions o;
  o.grid.alpha.step_deg = o.grid.beta.step_deg = step;
  o.Q = Q;
  o.bounds.v_max << 0.005, 0.005, 0.005;
  o.bounds.u12 = o.bounds.u13 = o.bounds.u23 = 0.005;
  o.sigma = 2e-5;
  o.joint = JointOptions::ForSearch(JointSearch::kQuick);
  o.joint.joint = true;
  o.joint.tolerance = tolerance;
  o.joint.milp_time_limit_s = 0;  // no exact stage: the greedy search suffices here
  o.joint.restarts = 6;
  o.joint.exchange_max_moves = 20;
  return o;
}

Eigen::Matrix3d Permutation() {
  Eigen::Matrix3d P;
  P << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  return P;
}
Eigen::Matrix3d RotZ90() {
  Eigen::Matrix3d R;
  R << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  return R;
}

using Point = std::pair<long, long>;  // angles in millidegrees
Point At(double alpha_deg, double beta_deg) { return {std::lround(alpha_deg * 1000), std::lround(beta_deg * 1000)}; }

// Every block's every target: weights only at shared positions and at
// admissible (point, group) pairs of that block, Σ w f̄ = a with f̄ from the
// block's own Q, and Σ|w| within (1 + tol)(1 + 1e-6) of the block's own
// optimum on the full grid (the per-target plan, Clp).
void CheckPlan(const MultiBlockPlan& plan, const std::vector<PlanOptions>& blocks) {
  REQUIRE(plan.ok);
  REQUIRE(plan.blocks.size() == blocks.size());
  std::set<Point> shared;
  for (const auto& p : plan.positions) shared.insert(At(p.alpha_deg, p.beta_deg));
  REQUIRE(shared.size() == plan.positions.size());
  CHECK(plan.run_time.positions == int(plan.positions.size()));
  for (size_t b = 0; b < blocks.size(); ++b) {
    PlanOptions own_options = blocks[b];
    own_options.joint.joint = false;
    own_options.solver.kind = SolverKind::kClp;
    const Plan own = ComputePlan(own_options);
    REQUIRE(own.summary.ok);
    const auto& targets = plan.blocks[b].targets;
    REQUIRE(targets.size() == own.targets.size());
    for (size_t k = 0; k < targets.size(); ++k) {
      INFO("block " << b + 1 << ", target " << targets[k].target.name);
      REQUIRE(targets[k].target.name == own.targets[k].target.name);
      Vector18 sum = Vector18::Zero();
      double l1 = 0;
      for (const auto& w : targets[k].weights) {
        CHECK(shared.count(At(w.alpha_deg, w.beta_deg)) == 1);
        CHECK(SignMargin(blocks[b].Q, blocks[b].bounds, w.alpha_deg * kDegToRad, w.beta_deg * kDegToRad, w.group) >
              kMinSignMargin);
        sum += w.weight * Regressor(blocks[b].Q, w.alpha_deg * kDegToRad, w.beta_deg * kDegToRad, w.group);
        l1 += std::abs(w.weight);
      }
      CHECK((sum - own.targets[k].target.a).cwiseAbs().maxCoeff() < 1e-9);
      CHECK(l1 <= (1 + blocks[b].joint.tolerance) * (1 + 1e-6) * own.targets[k].guaranteed_error);
      CHECK(std::abs(l1 - targets[k].guaranteed_error) <= 1e-9 * l1);
    }
  }
}

}  // namespace

TEST_CASE("multi-block plan: one block gives ComputePlan's positions", "[multi_block]") {
  const std::vector<PlanOptions> blocks = {Options(kStep, Eigen::Matrix3d::Identity(), 0)};
  const MultiBlockPlan plan = ComputeMultiBlockPlan(blocks);
  const Plan single = ComputePlan(blocks[0]);
  REQUIRE(plan.ok);
  REQUIRE(single.summary.ok);
  REQUIRE(plan.positions.size() == single.positions.size());
  for (size_t i = 0; i < plan.positions.size(); ++i) {
    CHECK(plan.positions[i].alpha_deg == single.positions[i].alpha_deg);
    CHECK(plan.positions[i].beta_deg == single.positions[i].beta_deg);
  }
  CHECK(plan.run_time.total_s == Approx(single.run_time->total_s));
  CheckPlan(plan, blocks);
}

TEST_CASE("multi-block plan: axis-permuted blocks share the stand positions", "[multi_block]") {
  const std::vector<PlanOptions> blocks = {Options(kStep, Eigen::Matrix3d::Identity(), 0),
                                           Options(kStep, Permutation(), 0), Options(kStep, RotZ90(), 0)};
  const MultiBlockPlan plan = ComputeMultiBlockPlan(blocks, kFewSwaps);
  CheckPlan(plan, blocks);
  REQUIRE(plan.single_run_times.size() == 3);
  // Each of these mountings only relabels the stand's axes for the block, so
  // one block's plan can serve all three: far fewer than the singles' sum.
  size_t singles = 0;
  for (const auto& r : plan.single_run_times) singles += size_t(r.positions);
  CHECK(plan.positions.size() * 2 <= singles);
  CHECK(plan.run_time.total_s <= 0.5 * plan.single_total_s);
  CHECK(plan.exchange_status.empty());  // no whole-grid exchange at tolerance 0
  // The stand's bound is the best block's: here at the identity block's own optimum.
  for (int k = 0; k < 3; ++k) {
    const std::string name = plan.blocks[0].targets[size_t(k)].target.name;
    double best = 1e300;
    for (int b = 0; b < 3; ++b) best = std::min(best, BlockError(plan, b, name));
    CHECK(best <= plan.single_plans[0].targets[size_t(k)].guaranteed_error * (1 + 1e-6));
  }
}

TEST_CASE("multi-block plan: a generic mounting within tolerance", "[multi_block]") {
  const Eigen::Matrix3d generic = MountingFromAngles(30 * kDegToRad, 20 * kDegToRad, 45 * kDegToRad);
  std::vector<PlanOptions> blocks = {Options(kStep, Eigen::Matrix3d::Identity(), 0.05), Options(kStep, generic, 0.05)};
  blocks[1].bounds.u12 = 0.004;  // block bounds may differ
  const MultiBlockPlan plan = ComputeMultiBlockPlan(blocks, kFewSwaps);
  CheckPlan(plan, blocks);
  // The stand targets of the first block stay at its own optimum, so the
  // stand's bound is never wider than the first block's single run gives.
  PlanOptions own_options = blocks[0];
  own_options.joint.joint = false;
  const Plan own = ComputePlan(own_options);
  int stand = 0;
  for (size_t k = 0; k < own.targets.size(); ++k) {
    const Vector18& a = own.targets[k].target.a;
    if (!(a.tail(15).isZero() && IsStandTarget(a))) continue;
    ++stand;
    INFO(own.targets[k].target.name);
    CHECK(plan.blocks[0].targets[k].guaranteed_error <= own.targets[k].guaranteed_error * (1 + 1e-6));
    CHECK(std::min(BlockError(plan, 0, own.targets[k].target.name), BlockError(plan, 1, own.targets[k].target.name)) <=
          plan.single_plans[0].targets[k].guaranteed_error * (1 + 1e-9));
  }
  CHECK(stand == 3);
  // Never worse than running the blocks one after the other.
  CHECK(plan.positions.size() <= size_t(plan.single_run_times[0].positions + plan.single_run_times[1].positions));
  // At tolerance > 0 the whole-grid exchange runs after the pool search, and
  // its set (certified above) is no larger than the pool search's.
  CHECK(!plan.exchange_status.empty());
  CHECK(plan.searched_positions > 0);
  CHECK(plan.positions.size() <= size_t(plan.searched_positions));
}

TEST_CASE("multi-block plan: without plan.joint, the union of the blocks' per-target plans", "[multi_block]") {
  std::vector<PlanOptions> blocks = {Options(kStep, Eigen::Matrix3d::Identity(), 0), Options(kStep, Permutation(), 0)};
  for (auto& b : blocks) b.joint.joint = false;
  const MultiBlockPlan plan = ComputeMultiBlockPlan(blocks);
  CheckPlan(plan, blocks);
  std::set<Point> expected;
  for (const auto& b : blocks)
    for (const auto& p : ComputePlan(b).positions) expected.insert(At(p.alpha_deg, p.beta_deg));
  std::set<Point> got;
  for (const auto& p : plan.positions) got.insert(At(p.alpha_deg, p.beta_deg));
  CHECK(got == expected);
}

TEST_CASE("multi-block plan: shared options must agree", "[multi_block]") {
  std::vector<PlanOptions> blocks = {Options(kStep, Eigen::Matrix3d::Identity(), 0),
                                     Options(kStep / 2, Permutation(), 0)};
  MultiBlockPlan plan = ComputeMultiBlockPlan(blocks);
  CHECK_FALSE(plan.ok);
  CHECK(plan.message.find("block 2: grid differs") != std::string::npos);
  CHECK(plan.positions.empty());
  blocks[1] = Options(kStep, Permutation(), 0);
  blocks[1].bounds.v_max(0) = 0.004;
  CHECK(ComputeMultiBlockPlan(blocks).message.find("bounds.v_max") != std::string::npos);
  blocks[1] = Options(kStep, Permutation(), 0.1);
  CHECK(ComputeMultiBlockPlan(blocks).message.find("plan (joint search options)") != std::string::npos);
  CHECK_FALSE(ValidateMultiBlock({}).ok());
  CHECK_FALSE(ValidateMultiBlock(std::vector<PlanOptions>(kMaxBlocks + 1, blocks[0])).ok());
  CHECK(ValidateMultiBlock(std::vector<PlanOptions>(kMaxBlocks, blocks[0])).ok());
}
