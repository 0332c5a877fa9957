// Joint plan: one set of positions for all targets, every group
// used at every chosen position, each target within tolerance of its own optimum.
#include <catch2/catch.hpp>

#include "support/reference_model.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "standcal/estimator/estimates.hpp"
#include "standcal/estimator/joint_plan.hpp"
#include "standcal/estimator/plan.hpp"

using namespace standcal;
using namespace standcal::estimator;

namespace {

PlanOptions CoarseGridOptions(double step, bool joint, double tolerance) {
  PlanOptions o;
  o.grid.alpha.step_deg = o.grid.beta.step_deg = step;
  o.bounds.v_max << 0.01356, 0, 0;
  o.bounds.u12 = 0.00408;
  o.bounds.u13 = o.bounds.u23 = 0.01764;
  o.sigma = 1e-6;
  o.joint.joint = joint;
  o.joint.tolerance = tolerance;
  o.joint.milp_time_limit_s = 3;
  // Less search than the defaults: the suite also runs under ASan, and the
  // exact stage finishes what the search leaves.
  o.joint.restarts = 20;
  o.joint.local_search_iterations = 4000;
  o.joint.exchange_time_limit_s = 15;  // 10° grid: the first improvements come within a second
  return o;
}

const Plan& OwnPlan() {
  static const Plan p = ComputePlan(CoarseGridOptions(10, false, 0));
  return p;
}
// Each computed on first use only (ctest runs every test case in its own process).
const Plan& JointPlan(double tolerance) {
  if (tolerance == 0) {
    static const Plan p0 = ComputePlan(CoarseGridOptions(10, true, 0.0));
    return p0;
  }
  static const Plan p5 = ComputePlan(CoarseGridOptions(10, true, 0.05));
  return p5;
}

// Re-solve every target independently (Clp) on exactly the plan's positions.
std::vector<TargetSolution> ResolveOnPositions(const Plan& plan) {
  const AdmissibleSet full = BuildAdmissibleSet(plan.options.grid, plan.options.Q, plan.options.bounds);
  AdmissibleSet sub;
  sub.grid = full.grid;
  sub.Q = full.Q;
  sub.bounds = full.bounds;
  for (const auto& c : full.candidates)
    for (const auto& p : plan.positions)
      if (std::abs(full.AlphaDeg(c) - p.alpha_deg) < 1e-9 && std::abs(full.BetaDeg(c) - p.beta_deg) < 1e-9) {
        sub.candidates.push_back(c);
        ++sub.per_group[c.group];
      }
  SolverOptions clp;
  clp.kind = SolverKind::kClp;
  std::vector<Target> targets;
  for (const auto& t : plan.targets) targets.push_back(t.target);
  return MakeSolver(clp)->SolveAll(sub, targets);
}

// Re-solved on the plan's positions without the one at `drop`: does some
// target lose its budget (own optimum × `factor`) or its solution?
bool DropLosesSomeTarget(const Plan& plan, size_t drop, double factor) {
  Plan fewer = plan;
  fewer.positions.erase(fewer.positions.begin() + long(drop));
  const auto r = ResolveOnPositions(fewer);
  bool lost = false;
  for (size_t k = 0; k < r.size(); ++k)
    lost = lost || r[k].status != SolveStatus::kOptimal ||
           r[k].guaranteed_error > plan.joint->targets[k].own_optimum * factor;
  return lost;
}

void CheckJointPlan(const Plan& plan, double tolerance) {
  const Plan& own = OwnPlan();
  REQUIRE(own.summary.ok);
  INFO(plan.summary.BriefReport());
  REQUIRE(plan.summary.ok);
  REQUIRE(plan.joint.has_value());
  REQUIRE(plan.targets.size() == own.targets.size());
  // Independent re-solve on the chosen positions keeps every target within tolerance.
  const auto resolved = ResolveOnPositions(plan);
  for (size_t k = 0; k < own.targets.size(); ++k) {
    INFO(own.targets[k].target.name);
    REQUIRE(resolved[k].status == SolveStatus::kOptimal);
    CHECK(resolved[k].guaranteed_error <= own.targets[k].guaranteed_error * (1 + tolerance) * (1 + 1e-6));
    CHECK(plan.targets[k].guaranteed_error <= own.targets[k].guaranteed_error * (1 + tolerance) * (1 + 1e-6));
    CHECK(plan.targets[k].guaranteed_error == Approx(resolved[k].guaranteed_error).epsilon(1e-7));
    CHECK(plan.joint->targets[k].own_optimum == Approx(own.targets[k].guaranteed_error).epsilon(1e-9));
    // Unbiased, every weight at a chosen, admissible position.
    CHECK(
        UnbiasednessResidual(plan.options.Q, plan.targets[k].weights, plan.targets[k].target.a).cwiseAbs().maxCoeff() <
        1e-8);
    for (const auto& w : plan.targets[k].weights) {
      const bool chosen = std::any_of(plan.positions.begin(), plan.positions.end(), [&](const PlanPosition& p) {
        return p.alpha_deg == w.alpha_deg && p.beta_deg == w.beta_deg;
      });
      CHECK(chosen);
      CHECK(SignMargin(plan.options.Q, plan.options.bounds, w.alpha_deg * kDegToRad, w.beta_deg * kDegToRad, w.group) >
            kMinSignMargin);
    }
  }
  // No more positions than the union of the per-target plans; each listed once.
  CHECK(plan.positions.size() <= own.positions.size());
  CHECK(plan.joint->union_positions == int(own.positions.size()));
  std::set<std::pair<double, double>> seen;
  for (const auto& p : plan.positions) CHECK(seen.insert({p.alpha_deg, p.beta_deg}).second);
  CHECK(plan.joint->lower_bound >= 1);
  CHECK(plan.joint->lower_bound <= int(plan.positions.size()));
  // Run time reported for the plan's (optimised) order.
  REQUIRE(plan.run_time.has_value());
  const RunTime r = ExpectedRunTime(plan.positions, plan.options.motion);
  CHECK(plan.run_time->total_s == Approx(r.total_s).epsilon(1e-12));
  CHECK(plan.run_time->positions == int(plan.positions.size()));
  CHECK(r.total_s ==
        Approx(r.moves_s + plan.positions.size() * (plan.options.motion.settle_s + plan.options.motion.dwell_s)));
}

}  // namespace

TEST_CASE("joint plan at tolerance 0 keeps every target at its own optimum with fewer positions", "[long]") {
  CheckJointPlan(JointPlan(0.0), 0.0);
}

TEST_CASE("joint plan at tolerance 0.05: within 5 % and no more positions than at tolerance 0", "[long]") {
  CheckJointPlan(JointPlan(0.05), 0.05);
  CHECK(JointPlan(0.05).positions.size() <= JointPlan(0.0).positions.size());
}

TEST_CASE("joint plan at tolerance 0 is minimal: dropping any one position loses some target's optimum", "[long]") {
  const Plan& plan = JointPlan(0.0);
  const Plan& own = OwnPlan();
  REQUIRE(plan.summary.ok);
  REQUIRE(plan.positions.size() >= 2);
  for (size_t drop = 0; drop < plan.positions.size(); ++drop) {
    Plan fewer = plan;
    fewer.positions.erase(fewer.positions.begin() + long(drop));
    const auto resolved = ResolveOnPositions(fewer);
    bool some_target_worse = false;
    for (size_t k = 0; k < own.targets.size(); ++k)
      some_target_worse = some_target_worse || resolved[k].status != SolveStatus::kOptimal ||
                          resolved[k].guaranteed_error > own.targets[k].guaranteed_error * (1 + 1e-6);
    INFO("dropped (" << plan.positions[drop].alpha_deg << ", " << plan.positions[drop].beta_deg << ")");
    CHECK(some_target_worse);
  }
  // The lower bound is the MILP's over named targets, and a number of positions.
  CHECK(!plan.joint->lower_bound_targets.empty());
  // 18 linearly independent targets, at most 3 regressors per position.
  CHECK(plan.joint->rank_bound == 6);
  CHECK(JointPlan(0.05).joint->lower_bound >= 6);
  CHECK(plan.joint->restarts == plan.options.joint.restarts);
  CHECK(plan.joint->heuristic_positions >= int(plan.positions.size()));
}

TEST_CASE("joint plan exact stage: improves a weak search, stays minimal, and bounds from below", "[long]") {
  // One greedy restart and no local search leave a poor set; the exact
  // stage (Cbc on the core targets' tight sets) must find a smaller one that
  // an independent re-solve accepts, and with no exact stage the bound falls
  // back to the rank bound.
  PlanOptions o = CoarseGridOptions(15, true, 0.0);
  o.joint.restarts = 1;
  o.joint.local_search_iterations = 0;
  // Cbc needs about a second here; the limit is generous so that a slow or
  // loaded machine does not stop the exact stage this case is about.
  o.joint.milp_time_limit_s = 300;
  const Plan plan = ComputePlan(o);
  REQUIRE(plan.summary.ok);
  REQUIRE(plan.joint.has_value());
  INFO(plan.joint->milp_status);
  CHECK(plan.joint->milp_positions > 0);
  CHECK(int(plan.positions.size()) == plan.joint->milp_positions);
  CHECK(plan.joint->milp_positions < plan.joint->heuristic_positions);
  CHECK(plan.joint->lower_bound > plan.joint->rank_bound);
  CHECK(plan.joint->lower_bound <= int(plan.positions.size()));
  // 15° grid: Cbc completes both MILPs in about a second (not always under
  // ASan on a loaded machine, where the time limit may stop them); when both
  // are complete the proof holds: lower bound = positions.
  const std::string& status = plan.joint->milp_status;
  if (status.find("time limit") == std::string::npos && status.find("stopped") == std::string::npos) {
    CHECK(plan.joint->proven_optimal);
    CHECK(plan.joint->lower_bound == int(plan.positions.size()));
  }
  const auto resolved = ResolveOnPositions(plan);
  for (size_t k = 0; k < plan.targets.size(); ++k) {
    INFO(plan.targets[k].target.name);
    CHECK(resolved[k].guaranteed_error <= plan.joint->targets[k].own_optimum * (1 + 1e-6));
  }
  // Minimal: dropping any one position loses some target's optimum.
  for (size_t drop = 0; drop < plan.positions.size(); ++drop) CHECK(DropLosesSomeTarget(plan, drop, 1 + 1e-6));
  PlanOptions none = o;
  none.joint.milp_time_limit_s = 0;
  const Plan weak = ComputePlan(none);
  REQUIRE(weak.joint.has_value());
  CHECK(weak.joint->milp_positions == 0);
  CHECK(weak.joint->lower_bound == std::min(weak.joint->rank_bound, int(weak.positions.size())));
  CHECK(weak.positions.size() > plan.positions.size());
}

TEST_CASE("joint plan: the default (joint: false) plan is unchanged") {
  const Plan& own = OwnPlan();
  CHECK(!own.joint.has_value());
  CHECK(!own.run_time.has_value());
  CHECK(own.positions.size() == UnionOfPositions(own.targets).size());
  CHECK(PlanToYaml(own).find("run_time") == std::string::npos);
}

TEST_CASE("joint plan.yaml round-trips: weights, visiting order and run time", "[long]") {
  const Plan& plan = JointPlan(0.05);
  const std::string text = PlanToYaml(plan);
  CHECK(text.find("run_time:") != std::string::npos);
  CHECK(text.find("joint:") != std::string::npos);
  const Plan back = PlanFromYaml(config::Section::LoadString(text, "plan.yaml"), plan.options);
  REQUIRE(back.targets.size() == plan.targets.size());
  REQUIRE(back.positions.size() == plan.positions.size());
  for (size_t i = 0; i < plan.positions.size(); ++i) {
    CHECK(back.positions[i].alpha_deg == plan.positions[i].alpha_deg);
    CHECK(back.positions[i].beta_deg == plan.positions[i].beta_deg);
  }
  REQUIRE(back.run_time.has_value());
  CHECK(back.run_time->total_s == Approx(plan.run_time->total_s).epsilon(1e-12));
  for (const auto& t : back.targets) CHECK(t.max_residual < 1e-8);
}

TEST_CASE("joint plan: estimates from exact-model measurements lie within their bounds", "[long]") {
  const Plan& plan = JointPlan(0.05);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  EstimationOptions options;
  options.sigma = 1e-6;
  for (int trial = 0; trial < 3; ++trial) {
    // Within this plan's a-priori bounds (v_max = [0.01356, 0, 0]: Δα − α* and ε are 0).
    standcal::reference::Draw d;
    d.angle = 3e-3;
    standcal::reference::Block block = standcal::reference::RandomBlock(rng, d);
    block.dalpha = block.alpha_star;
    block.epsilon = 0;
    options.g_model = block.g_model;
    std::vector<PositionMeasurement> m;
    for (size_t i = 0; i < plan.positions.size(); ++i) {
      PositionMeasurement pm;
      pm.plan_index = int(i);
      pm.alpha_deg = plan.positions[i].alpha_deg;
      pm.beta_deg = plan.positions[i].beta_deg;
      pm.mean_reading = standcal::reference::Reading(block, pm.alpha_deg * kDegToRad, pm.beta_deg * kDegToRad);
      for (int p = 0; p < 3; ++p) pm.mean_reading(p) += *options.sigma * block.g_model * u(rng);
      m.push_back(pm);
    }
    const auto r = EstimateFromMeasurements(plan, m, options);
    REQUIRE(r.summary.ok);
    INFO(r.Problem());
    CHECK(r.Trustworthy());
    REQUIRE(r.parameters.size() == plan.targets.size());
    const Vector18 truth = standcal::reference::Targets(block);
    for (size_t k = 0; k < r.parameters.size(); ++k) {
      INFO(r.parameters[k].name);
      REQUIRE(r.parameters[k].guaranteed_error.has_value());
      CHECK(std::abs(r.parameters[k].estimate - truth(long(k))) <= *r.parameters[k].guaranteed_error);
    }
  }
}

TEST_CASE("plan: section is parsed and checked") {
  const auto o = PlanOptions::FromYaml(config::Section::LoadString(
      "plan: {joint: true, tolerance: 0.05, restarts: 7, local_search_iterations: 123, exchange_time_limit_s: 7.5, "
      "speed_deg_s: [10, 15], accel_deg_s2: [20, 25], settle_s: 1, dwell_s: 5}\n",
      "p.yaml"));
  CHECK(o.joint.joint);
  CHECK(o.joint.tolerance == 0.05);
  CHECK(o.joint.restarts == 7);
  CHECK(o.joint.local_search_iterations == 123);
  CHECK(o.joint.exchange_time_limit_s == 7.5);
  CHECK(o.motion.speed_deg_s[1] == 15);
  CHECK(o.motion.accel_deg_s2[0] == 20);
  CHECK(o.motion.settle_s == 1);
  CHECK(o.motion.dwell_s == 5);
  const auto shipped = PlanOptions::FromYaml(
      config::Section::LoadFile(std::string(STANDCAL_SOURCE_DIR) + "/config/paper-2022-joint.yaml"));
  CHECK(shipped.joint.joint);
  CHECK(shipped.joint.tolerance == 0.0);
  CHECK(shipped.Validate().ok());
  const auto d = PlanOptions::FromYaml(config::Section::LoadString("convention: A1\n", "p.yaml"));
  CHECK(!d.joint.joint);
  CHECK(d.motion.speed_deg_s[0] == 20);
  CHECK(d.motion.accel_deg_s2[1] == 60);
  for (const char* bad :
       {"plan: {joint: maybe}\n", "plan: {tolerance: -1}\n", "plan: {speed_deg_s: [0, 1]}\n", "plan: {order: fast}\n",
        "plan: {restarts: 0}\n", "plan: {restarts: 2.5}\n", "plan: {exchange_time_limit_s: -1}\n"}) {
    INFO(bad);
    CHECK_THROWS_AS(PlanOptions::FromYaml(config::Section::LoadString(bad, "p.yaml")), config::ConfigError);
  }
}

TEST_CASE(
    "joint plan whole-grid exchange at tolerance 0.05 finds fewer positions than the pool stages and a minimal set",
    "[long]") {
  // The pool stages see only positions tight for some target and columns
  // within the pool slack; the exchange searches the whole grid. On the 10°
  // grid it must find a smaller set than the pool stages alone, one that an
  // independent re-solve accepts and from which no position can be dropped.
  PlanOptions o = CoarseGridOptions(10, true, 0.05);
  o.joint.exchange_time_limit_s = 0;
  const Plan pool_only = ComputePlan(o);
  REQUIRE(pool_only.summary.ok);
  CHECK(pool_only.joint->exchange_positions == 0);
  CHECK(pool_only.joint->exchange_status.empty());
  const Plan& plan = JointPlan(0.05);  // the same options with the exchange
  CheckJointPlan(plan, 0.05);
  INFO(plan.joint->exchange_status);
  CHECK(!plan.joint->exchange_status.empty());
  CHECK(plan.positions.size() < pool_only.positions.size());
  CHECK(plan.joint->exchange_positions == int(plan.positions.size()));
  // Minimal: dropping any one position takes some target past 5 %.
  for (size_t drop = 0; drop < plan.positions.size(); ++drop) {
    INFO("dropped (" << plan.positions[drop].alpha_deg << ", " << plan.positions[drop].beta_deg << ")");
    CHECK(DropLosesSomeTarget(plan, drop, 1.05));
  }
}
