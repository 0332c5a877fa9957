// The fast plan solver (solver.kind: fast) against the Clp reference:
// same optimal values to 1e-9 relative on every target, basic supports,
// unbiasedness, admissibility identical to BuildAdmissibleSet, and a
// certificate equal to the reference certificate.
#include <catch2/catch.hpp>

#include <cmath>
#include <set>
#include <tuple>

#include "standcal/estimator/plan.hpp"

using namespace standcal;
using namespace standcal::estimator;

namespace {

PlanOptions PaperBounds(double step) {
  PlanOptions o;
  o.grid.alpha.step_deg = o.grid.beta.step_deg = step;
  o.bounds.v_max << 0.01356, 0, 0;
  o.bounds.u12 = 0.00408;
  o.bounds.u13 = o.bounds.u23 = 0.01764;
  return o;
}

using Key = std::tuple<long long, long long, int>;
Key KeyOf(double alpha_deg, double beta_deg, int group) {
  return {std::llround(alpha_deg * 1e9), std::llround(beta_deg * 1e9), group};
}

std::set<Key> CandidateKeys(const AdmissibleSet& set) {
  std::set<Key> keys;
  for (const auto& c : set.candidates) keys.insert(KeyOf(set.AlphaDeg(c), set.BetaDeg(c), c.group));
  return keys;
}

// The fast plan's contract, target by target, against the Clp plan of the same options.
void CheckFastAgainstClp(const PlanOptions& options) {
  PlanOptions o = options;
  o.solver.kind = SolverKind::kClp;
  const Plan clp = ComputePlan(o);
  o.solver.kind = SolverKind::kFast;
  const Plan fast = ComputePlan(o);
  REQUIRE(clp.summary.ok);
  INFO(fast.summary.BriefReport());
  REQUIRE(fast.summary.ok);
  REQUIRE(fast.targets.size() == clp.targets.size());
  CHECK(fast.summary.candidates == clp.summary.candidates);
  CHECK(fast.summary.candidates_per_group == clp.summary.candidates_per_group);
  const AdmissibleSet set = BuildAdmissibleSet(o.grid, o.Q, o.bounds);
  const std::set<Key> admissible = CandidateKeys(set);
  for (size_t k = 0; k < fast.targets.size(); ++k) {
    const TargetSolution& f = fast.targets[k];
    const TargetSolution& c = clp.targets[k];
    INFO(f.target.name << ": fast " << f.guaranteed_error << " clp " << c.guaranteed_error << " — " << f.message);
    REQUIRE(f.status == SolveStatus::kOptimal);
    // Solved by the fast path itself, not by its Clp fallback.
    CHECK(f.message.rfind("fast column generation", 0) == 0);
    CHECK(std::abs(f.guaranteed_error - c.guaranteed_error) <= 1e-9 * c.guaranteed_error);
    CHECK(f.optimality_gap <= 1e-9);
    CHECK(f.lower_bound <= f.guaranteed_error * (1 + 1e-12));
    CHECK(f.lower_bound >= c.guaranteed_error * (1 - 1e-9));
    CHECK(!f.weights.empty());
    CHECK(f.weights.size() <= 18);
    double sum_abs = 0;
    for (const auto& w : f.weights) {
      sum_abs += std::abs(w.weight);
      CHECK(std::abs(w.weight) > o.solver.support_threshold);
      CHECK(SignMargin(o.Q, o.bounds, w.alpha_deg * kDegToRad, w.beta_deg * kDegToRad, w.group) > kMinSignMargin);
      CHECK(admissible.count(KeyOf(w.alpha_deg, w.beta_deg, w.group)) == 1);
    }
    CHECK(sum_abs == Approx(f.guaranteed_error).epsilon(1e-12));
    CHECK(UnbiasednessResidual(o.Q, f.weights, f.target.a).cwiseAbs().maxCoeff() < 1e-8);
    CHECK(f.max_residual < 1e-8);
  }
}

}  // namespace

TEST_CASE("fast solver is the default and is selected by solver.kind") {
  CHECK(SolverOptions{}.kind == SolverKind::kFast);
  CHECK(std::string(ToString(SolverKind::kFast)) == "fast");
  CHECK(PlanOptions::FromYaml(config::Section::LoadString("{}\n", "a.yaml")).solver.kind == SolverKind::kFast);
  CHECK(PlanOptions::FromYaml(config::Section::LoadString("solver: {kind: clp}\n", "a.yaml")).solver.kind ==
        SolverKind::kClp);
  CHECK(PlanOptions::FromYaml(config::Section::LoadString("solver: {kind: fast}\n", "a.yaml")).solver.kind ==
        SolverKind::kFast);
  CHECK_THROWS_AS(PlanOptions::FromYaml(config::Section::LoadString("solver: {kind: quick}\n", "a.yaml")),
                  config::ConfigError);
}

TEST_CASE("fast and Clp agree on every target: A1, A2, rotated mounting, 5° and 2° grids") {
  struct Case {
    const char* name;
    Convention convention;
    Eigen::Matrix3d Q;
    double step;
  };
  const Case cases[] = {
      {"A1, Q = I, 5°", Convention::kA1, Eigen::Matrix3d::Identity(), 5},
      {"A2, Q = I, 5°", Convention::kA2, Eigen::Matrix3d::Identity(), 5},
      {"A1, rotated, 5°", Convention::kA1, MountingFromAngles(0.5, 0.3, -0.8), 5},
      {"A2, rotated, 5°", Convention::kA2, MountingFromAngles(-0.2, 1.1, 2.0), 5},
      {"A1, Q = I, 2°", Convention::kA1, Eigen::Matrix3d::Identity(), 2},
      {"A2, rotated, 2°", Convention::kA2, MountingFromAngles(0.5, 0.3, -0.8), 2},
  };
  for (const auto& c : cases) {
    INFO(c.name);
    PlanOptions o = PaperBounds(c.step);
    o.convention = c.convention;
    o.Q = c.Q;
    CheckFastAgainstClp(o);
  }
}

TEST_CASE("fast and Clp agree on the paper's 1° grid (all 18 targets)", "[long]") {
  const auto root = config::Section::LoadFile(std::string(STANDCAL_SOURCE_DIR) + "/config/paper-2022.yaml");
  CheckFastAgainstClp(PlanOptions::FromYaml(root));
}

TEST_CASE("fast solver: other bounds, offset grids and zero bounds (boundary points) agree with Clp") {
  PlanOptions o;  // no bounds at all: every point with M_p != 0 is admissible, cos 90° = 6e-17 is not
  o.grid.alpha = {0, 360, 6};
  o.grid.beta = {0, 360, 6};
  CheckFastAgainstClp(o);
  o = PaperBounds(1);
  o.grid.alpha = {-17.5, 190, 3.7};
  o.grid.beta = {3, 350, 4.3};
  o.bounds.v_max << 0.02, 0.01, 0.03;
  o.bounds.u12 = 0.05;
  o.Q = MountingFromAngles(0.1, -0.4, 0.9);
  CheckFastAgainstClp(o);
}

TEST_CASE("fast solver's admissible counts equal BuildAdmissibleSet's, including boundary points") {
  struct Case {
    Grid grid;
    Eigen::Matrix3d Q;
    SignBounds bounds;
  };
  SignBounds none, paper, wide;
  paper.v_max << 0.01356, 0, 0;
  paper.u12 = 0.00408;
  paper.u13 = paper.u23 = 0.01764;
  wide.v_max << 0.1, 0.05, 0.2;
  wide.u12 = 0.1, wide.u13 = 0.02, wide.u23 = 0.3;
  Grid g1, g2, g3;
  g1.alpha.step_deg = g1.beta.step_deg = 1;  // 90°, 180°, 270° on the grid: margins of 1e-16
  g2.alpha = {-90, 450, 7.5};
  g2.beta = {0, 360, 2.5};
  g3.alpha = {0, 360, 15};
  g3.beta = {0, 360, 15};
  const Case cases[] = {{g1, Eigen::Matrix3d::Identity(), none},
                        {g1, Eigen::Matrix3d::Identity(), paper},
                        {g2, MountingFromAngles(0, 0, M_PI / 2), none},
                        {g2, MountingFromAngles(0.3, 0.2, 0.1), wide},
                        {g3, MountingFromAngles(M_PI / 2, 0, 0), paper}};
  SolverOptions options;
  options.kind = SolverKind::kFast;
  for (const auto& c : cases) {
    const AdmissibleSet set = BuildAdmissibleSet(c.grid, c.Q, c.bounds);
    GridSolveInfo info;
    MakeSolver(options)->SolveGrid(c.grid, c.Q, c.bounds, {}, info);
    INFO("grid step " << c.grid.alpha.step_deg << ", " << set.candidates.size() << " candidates");
    CHECK(info.candidates == long(set.candidates.size()));
    CHECK(info.per_group == set.per_group);
  }
}

TEST_CASE("fast solver's certificate equals the reference certificate over the full candidate set") {
  const PlanOptions o = PaperBounds(5);
  const AdmissibleSet set = BuildAdmissibleSet(o.grid, o.Q, o.bounds);
  SolverOptions options;
  options.kind = SolverKind::kFast;
  const auto solved = MakeSolver(options)->SolveAll(set, Targets(Convention::kA1));
  REQUIRE(solved.size() == 18);
  for (const auto& s : solved) {
    INFO(s.target.name);
    REQUIRE(s.status == SolveStatus::kOptimal);
    TargetSolution reference = s;
    REQUIRE(internal::CertifyOptimality(set, s.dual, options, reference));
    CHECK(std::abs(reference.lower_bound - s.lower_bound) <= 1e-13 * s.lower_bound);
    // λ is dual feasible to 1e-12: no candidate has |f̄ᵀλ| > 1 + 1e-12.
    double max_dot = 0;
    for (const auto& c : set.candidates) max_dot = std::max(max_dot, std::abs(set.RegressorOf(c).dot(s.dual)));
    CHECK(max_dot <= 1 + 1e-11);
    CHECK(s.target.a.dot(s.dual) == Approx(s.guaranteed_error).epsilon(1e-11));
  }
}

TEST_CASE("fast solver on a given candidate subset agrees with Clp on the same subset") {
  const PlanOptions o = PaperBounds(4);
  AdmissibleSet set = BuildAdmissibleSet(o.grid, o.Q, o.bounds);
  // Drop every third candidate: runs with holes, not a whole grid.
  std::vector<Candidate> kept;
  for (size_t j = 0; j < set.candidates.size(); ++j)
    if (j % 3 != 1) kept.push_back(set.candidates[j]);
  set.candidates = kept;
  set.per_group = {0, 0, 0};
  for (const auto& c : kept) ++set.per_group[c.group];
  const std::set<Key> keys = CandidateKeys(set);
  SolverOptions fast_options, clp_options;
  fast_options.kind = SolverKind::kFast;
  clp_options.kind = SolverKind::kClp;
  const auto targets = Targets(Convention::kA2);
  const auto fast = MakeSolver(fast_options)->SolveAll(set, targets);
  const auto clp = MakeSolver(clp_options)->SolveAll(set, targets);
  for (size_t k = 0; k < targets.size(); ++k) {
    INFO(targets[k].name << ": " << fast[k].message);
    REQUIRE(fast[k].status == SolveStatus::kOptimal);
    REQUIRE(clp[k].status == SolveStatus::kOptimal);
    CHECK(fast[k].message.rfind("fast column generation", 0) == 0);
    CHECK(std::abs(fast[k].guaranteed_error - clp[k].guaranteed_error) <= 1e-9 * clp[k].guaranteed_error);
    CHECK(fast[k].weights.size() <= 18);
    for (const auto& w : fast[k].weights) CHECK(keys.count(KeyOf(w.alpha_deg, w.beta_deg, w.group)) == 1);
  }
}

TEST_CASE("fast solver on a grid that cannot identify every parameter reports what Clp reports") {
  PlanOptions o = PaperBounds(10);
  o.grid.alpha = {0, 40, 10};  // a small cap of orientations: the regressors do not span all 18 parameters
  o.grid.beta = {0, 350, 10};
  PlanOptions c = o;
  c.solver.kind = SolverKind::kClp;
  const Plan clp = ComputePlan(c);
  const Plan fast = ComputePlan(o);
  REQUIRE(fast.targets.size() == clp.targets.size());
  CHECK(!fast.summary.ok);
  for (size_t k = 0; k < fast.targets.size(); ++k) {
    INFO(fast.targets[k].target.name << ": " << fast.targets[k].message);
    CHECK(fast.targets[k].status == clp.targets[k].status);
    if (clp.targets[k].status == SolveStatus::kOptimal)
      CHECK(std::abs(fast.targets[k].guaranteed_error - clp.targets[k].guaranteed_error) <=
            1e-9 * clp.targets[k].guaranteed_error);
  }
}

TEST_CASE("fast solver reports a grid without an admissible point for some group") {
  PlanOptions o;
  o.grid.alpha = {90, 90, 1};
  o.grid.beta = {0, 360, 10};
  const Plan plan = ComputePlan(o);
  CHECK(!plan.summary.ok);
  CHECK(plan.summary.message.find("group 3") != std::string::npos);
  CHECK(plan.targets.empty());
}
