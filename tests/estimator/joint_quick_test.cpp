// The quick search's joint plan at tolerance > 0 (the run's default) on random
// setups — grids, mountings, a-priori bounds, conventions, tolerances —
// checked by code that does not share the search's path: the own optima by
// Clp on the whole admissible set with a weak-duality bound recomputed here,
// the plan's estimators summed and re-derived here from the regressors, and
// the certificate of each estimator on the chosen positions recomputed here
// from its dual.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "standcal/estimator/joint_plan.hpp"
#include "standcal/estimator/plan.hpp"

using namespace standcal::estimator;

namespace {

struct Setup {
  PlanOptions options;
  std::string name;
};

Setup RandomSetup(std::mt19937_64& rng, int index) {
  std::uniform_real_distribution<double> u(0, 1);
  Setup s;
  PlanOptions& o = s.options;
  o = PlanOptions();
  o.grid.alpha.step_deg = std::vector<double>{8, 9, 10, 12}[size_t(rng() % 4)];
  o.grid.beta.step_deg = std::vector<double>{8, 10, 12}[size_t(rng() % 3)];
  if (index % 3 != 0) o.Q = MountingFromAngles((u(rng) - 0.5) * 0.8, (u(rng) - 0.5) * 0.8, (u(rng) - 0.5) * 0.8);
  o.bounds.v_max << 0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng);
  o.bounds.u12 = 0.01 * u(rng);
  o.bounds.u13 = 0.01 * u(rng);
  o.bounds.u23 = 0.01 * u(rng);
  o.convention = index % 2 ? Convention::kA2 : Convention::kA1;
  o.joint = JointOptions::ForSearch(JointSearch::kQuick);
  o.joint.joint = true;
  o.joint.tolerance = std::vector<double>{0.02, 0.05, 0.1}[size_t(index % 3)];
  char name[200];
  std::snprintf(name, sizeof name, "setup %d: grid %g x %g deg, %s, %s, tolerance %g, v_max [%.4f %.4f %.4f]", index,
                o.grid.alpha.step_deg, o.grid.beta.step_deg, index % 3 ? "rotated mounting" : "Q = I",
                ToString(o.convention), o.joint.tolerance, o.bounds.v_max(0), o.bounds.v_max(1), o.bounds.v_max(2));
  s.name = name;
  return s;
}

// max_j |f̄_jᵀλ| over the candidates, and aᵀλ / that: a lower bound on the
// Σ|w| of every unbiased estimator over them (weak duality, MODEL.md §5).
double WeakDualityBound(const Eigen::Matrix3d& Q, const Grid& grid, const std::vector<Candidate>& candidates,
                        const Vector18& a, const Vector18& lambda) {
  double worst = 0;
  for (const auto& c : candidates)
    worst = std::max(worst, std::abs(Regressor(Q, grid.alpha.Value(c.alpha_index) * kDegToRad,
                                               grid.beta.Value(c.beta_index) * kDegToRad, c.group)
                                         .dot(lambda)));
  return worst > 0 ? a.dot(lambda) / worst : 0.0;
}

void CheckTolerantPlan(const Setup& s) {
  INFO(s.name);
  const PlanOptions& o = s.options;
  const Plan plan = ComputePlan(o);
  INFO(plan.summary.BriefReport());
  REQUIRE(plan.summary.ok);
  REQUIRE(plan.joint.has_value());
  INFO(plan.joint->milp_status << "; " << plan.joint->exchange_status);
  const double tol = o.joint.tolerance;

  // The reference: each target's optimum on the whole admissible set by Clp,
  // bounded from below by weak duality from Clp's dual, recomputed here.
  const AdmissibleSet full = BuildAdmissibleSet(o.grid, o.Q, o.bounds);
  SolverOptions clp;
  clp.kind = SolverKind::kClp;
  const auto targets = Targets(o.convention);
  const std::vector<TargetSolution> reference = MakeSolver(clp)->SolveAll(full, targets);

  std::set<std::pair<double, double>> chosen;
  for (const auto& p : plan.positions) CHECK(chosen.insert({p.alpha_deg, p.beta_deg}).second);
  std::vector<Candidate> at_chosen;
  for (const auto& c : full.candidates)
    if (chosen.count({full.AlphaDeg(c), full.BetaDeg(c)})) at_chosen.push_back(c);

  REQUIRE(plan.targets.size() == targets.size());
  for (size_t k = 0; k < targets.size(); ++k) {
    INFO(targets[k].name);
    REQUIRE(reference[k].status == SolveStatus::kOptimal);
    const double lower = WeakDualityBound(o.Q, o.grid, full.candidates, targets[k].a, reference[k].dual);
    CHECK(lower <= reference[k].guaranteed_error * (1 + 1e-12));
    CHECK(lower >= reference[k].guaranteed_error * (1 - 1e-8));
    // The plan's estimator, re-derived here: unbiased, every weight at a
    // chosen, admissible position, and Σ|w| within tolerance of the optimum.
    const TargetSolution& t = plan.targets[k];
    CHECK(t.status == SolveStatus::kOptimal);
    Vector18 residual = -targets[k].a;
    double sum = 0;
    for (const auto& w : t.weights) {
      CHECK(chosen.count({w.alpha_deg, w.beta_deg}) == 1);
      CHECK(SignMargin(o.Q, o.bounds, w.alpha_deg * kDegToRad, w.beta_deg * kDegToRad, w.group) > kMinSignMargin);
      residual += w.weight * Regressor(o.Q, w.alpha_deg * kDegToRad, w.beta_deg * kDegToRad, w.group);
      sum += std::abs(w.weight);
    }
    CHECK(residual.cwiseAbs().maxCoeff() < 1e-8);
    CHECK(sum == Approx(t.guaranteed_error).epsilon(1e-9));
    CHECK(sum <= lower * ((1 + tol) * (1 + 1e-6) + 1e-8));  // the plan's acceptance: (1 + tol)(1 + 1e-6)
    // Optimal on the chosen positions: its dual certifies it there.
    const double on_chosen = WeakDualityBound(o.Q, o.grid, at_chosen, targets[k].a, t.dual);
    CHECK(sum <= on_chosen * (1 + 1e-8));
    CHECK(plan.joint->targets[k].ratio <= (1 + tol) * (1 + 1e-6));
  }
  // Never more positions than the union of the per-target plans or the
  // greedy search's best set; the bound below them.
  CHECK(int(plan.positions.size()) <= plan.joint->union_positions);
  CHECK(int(plan.positions.size()) <= plan.joint->heuristic_positions);
  // The relaxation over the small pool bounds nothing on the grid: only
  // the rank bound is claimed.
  CHECK(plan.joint->lower_bound == std::min(plan.joint->rank_bound, int(plan.positions.size())));
  CHECK(plan.joint->LowerBoundScope() == "whole grid (rank bound)");
}

}  // namespace

TEST_CASE("quick joint plan at tolerance > 0: on random setups every target is certified within tolerance", "[long]") {
  std::mt19937_64 rng(2027);
  for (int i = 0; i < 6; ++i) CheckTolerantPlan(RandomSetup(rng, i));
}

TEST_CASE("quick joint plan at tolerance > 0: the same plan every time, from the relaxation's supports", "[long]") {
  std::mt19937_64 rng(7);
  const Setup s = RandomSetup(rng, 1);
  INFO(s.name);
  const Plan a = ComputePlan(s.options);
  const Plan b = ComputePlan(s.options);
  REQUIRE(a.summary.ok);
  REQUIRE(b.summary.ok);
  // A limit in moves, not seconds: the plan does not depend on the machine's load.
  REQUIRE(a.positions.size() == b.positions.size());
  for (size_t i = 0; i < a.positions.size(); ++i) {
    CHECK(a.positions[i].alpha_deg == b.positions[i].alpha_deg);
    CHECK(a.positions[i].beta_deg == b.positions[i].beta_deg);
  }
  INFO(a.joint->milp_status << "; " << a.joint->exchange_status);
  CHECK(a.joint->milp_status.find("reweighted supports start the whole-grid exchange") != std::string::npos);
  CHECK(a.joint->exchange_status.find("starts within budget") != std::string::npos);
  CHECK(a.joint->milp_positions == 0);  // no MILP on this path
}
