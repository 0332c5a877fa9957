// Optimal guaranteed estimators: the paper's setup reproduced; Clp vs Ipopt;
// plan.yaml contract; configuration errors.
#include <yaml-cpp/yaml.h>
#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "standcal/estimator/plan.hpp"

using namespace standcal;
using namespace standcal::estimator;

namespace {

const Plan& PaperPlan() {
  static const Plan plan = [] {
    const auto root = config::Section::LoadFile(std::string(STANDCAL_SOURCE_DIR) + "/config/paper-2022.yaml");
    return ComputePlan(PlanOptions::FromYaml(root));
  }();
  return plan;
}

std::map<std::string, double> PaperSumAbs() {
  std::map<std::string, double> out;
  const YAML::Node tables = YAML::LoadFile(std::string(STANDCAL_SOURCE_DIR) + "/config/paper-2022-tables.yaml");
  for (const auto& row : tables["targets"]) out[row["name"].as<std::string>()] = row["sum_abs_weights"].as<double>();
  return out;
}

void CheckSolutionContract(const Plan& plan) {
  const AdmissibleSet set = BuildAdmissibleSet(plan.options.grid, plan.options.Q, plan.options.bounds);
  for (const auto& t : plan.targets) {
    INFO(t.target.name);
    REQUIRE(t.status == SolveStatus::kOptimal);
    CHECK(t.weights.size() <= 18);
    double sum_abs = 0;
    for (const auto& w : t.weights) {
      sum_abs += std::abs(w.weight);
      CHECK(SignMargin(plan.options.Q, plan.options.bounds, w.alpha_deg * kDegToRad, w.beta_deg * kDegToRad, w.group) >
            0);
    }
    CHECK(sum_abs == Approx(t.guaranteed_error).epsilon(1e-12));
    CHECK(UnbiasednessResidual(plan.options.Q, t.weights, t.target.a).cwiseAbs().maxCoeff() < 1e-8);
    CHECK(t.guaranteed_error == Approx(t.lp_objective).epsilon(1e-6));
  }
}

PlanOptions CoarseGridOptions(double step) {
  PlanOptions o;
  o.grid.alpha.step_deg = o.grid.beta.step_deg = step;
  o.bounds.v_max << 0.01356, 0, 0;
  o.bounds.u12 = 0.00408;
  o.bounds.u13 = o.bounds.u23 = 0.01764;
  return o;
}

}  // namespace

TEST_CASE("paper setup: optimal guaranteed errors equal the paper's for all targets but epsilon") {
  const Plan& plan = PaperPlan();
  REQUIRE(plan.summary.ok);
  REQUIRE(plan.targets.size() == 18);
  const auto paper = PaperSumAbs();
  for (const auto& t : plan.targets) {
    INFO(t.target.name << " optimum " << t.guaranteed_error << " paper " << paper.at(t.target.name));
    if (t.target.name == "epsilon") {
      // The paper's epsilon points are not admissible under these bounds (their
      // sign margin is negative), so its 1.031 is not attainable here; the
      // optimum over this admissible set is larger.
      CHECK(t.guaranteed_error > paper.at("epsilon"));
      CHECK(t.guaranteed_error < 1.05);
    } else {
      CHECK(std::abs(t.guaranteed_error - paper.at(t.target.name)) < 1e-4);
    }
  }
}

TEST_CASE("paper setup: every estimator is unbiased, basic and admissible") {
  CheckSolutionContract(PaperPlan());
  // Each position listed once, and every support point is one of them.
  const Plan& plan = PaperPlan();
  for (size_t i = 0; i < plan.positions.size(); ++i)
    for (size_t j = i + 1; j < plan.positions.size(); ++j)
      REQUIRE(!(plan.positions[i].alpha_deg == plan.positions[j].alpha_deg &&
                plan.positions[i].beta_deg == plan.positions[j].beta_deg));
  size_t referenced = 0;
  for (const auto& p : plan.positions) referenced += p.targets.size();
  CHECK(referenced >= plan.targets.size());
}

TEST_CASE("plan.yaml carries full precision: weights read back are unbiased to 1e-8") {
  const Plan& plan = PaperPlan();
  const std::string text = PlanToYaml(plan);
  const auto file = config::Section::LoadString(text, "plan.yaml");
  const YAML::Node root = file.node();
  REQUIRE(root["targets"].size() == 18);
  REQUIRE(root["positions"].size() == plan.positions.size());
  // The contract's key names.
  for (const char* key : {"name", "a", "guaranteed_error", "weights"}) REQUIRE(root["targets"][0][key]);
  for (const char* key : {"alpha", "beta", "targets"}) REQUIRE(root["positions"][0][key]);
  const Plan back = PlanFromYaml(file, plan.options);
  for (size_t k = 0; k < back.targets.size(); ++k) {
    INFO(back.targets[k].target.name);
    CHECK(back.targets[k].max_residual < 1e-8);
    CHECK(back.targets[k].guaranteed_error == plan.targets[k].guaranteed_error);
    REQUIRE(back.targets[k].weights.size() == plan.targets[k].weights.size());
    for (size_t i = 0; i < back.targets[k].weights.size(); ++i)
      CHECK(back.targets[k].weights[i].weight == plan.targets[k].weights[i].weight);
  }
}

TEST_CASE("Clp and Ipopt agree to 1e-6 relative (A1, A2, non-identity Q)", "[long]") {
  struct Case {
    const char* name;
    Convention convention;
    Eigen::Matrix3d Q;
  };
  const Case cases[] = {
      {"A1, Q = I", Convention::kA1, Eigen::Matrix3d::Identity()},
      {"A2, Q = I", Convention::kA2, Eigen::Matrix3d::Identity()},
      {"A1, rotated mounting", Convention::kA1, MountingFromAngles(0.5, 0.3, -0.8)},
  };
  for (const auto& c : cases) {
    INFO(c.name);
    PlanOptions o = CoarseGridOptions(10);
    o.convention = c.convention;
    o.Q = c.Q;
    o.solver.kind = SolverKind::kClp;
    const Plan clp = ComputePlan(o);
    REQUIRE(clp.summary.ok);
    CheckSolutionContract(clp);
    o.solver.kind = SolverKind::kIpopt;
    const Plan ipopt = ComputePlan(o);
    REQUIRE(ipopt.summary.ok);
    for (size_t k = 0; k < clp.targets.size(); ++k) {
      INFO(clp.targets[k].target.name << " clp " << clp.targets[k].lp_objective << " ipopt "
                                      << ipopt.targets[k].lp_objective);
      CHECK(std::abs(clp.targets[k].lp_objective - ipopt.targets[k].lp_objective) < 1e-6 * clp.targets[k].lp_objective);
    }
  }
}

TEST_CASE("a rotated mounting changes the plan but keeps it optimal and unbiased") {
  PlanOptions o = CoarseGridOptions(5);
  const Plan identity = ComputePlan(o);
  // Swapping accelerometers 1 and 2 (a 90° turn about axis 3) permutes the
  // groups: the optimal errors of U11± and U22± trade places.
  o.Q = MountingFromAngles(0, 0, M_PI / 2);
  const Plan turned = ComputePlan(o);
  REQUIRE(turned.summary.ok);
  CheckSolutionContract(turned);
  auto err = [](const Plan& p, const char* n) {
    for (const auto& t : p.targets)
      if (t.target.name == n) return t.guaranteed_error;
    return -1.0;
  };
  CHECK(err(turned, "U11_plus") == Approx(err(identity, "U22_plus")).epsilon(1e-6));
  CHECK(err(turned, "U22_minus") == Approx(err(identity, "U11_minus")).epsilon(1e-6));
}

TEST_CASE("configuration errors name the file, the key and what is allowed") {
  struct Bad {
    const char* yaml;
    const char* key;
    const char* allowed;
  };
  const Bad cases[] = {
      {"grid: {alpha: [0, 360]}\n", "grid.alpha", "3 numbers"},
      {"grid: {alpha: [0, 360, -1]}\n", "grid.alpha", "step > 0"},
      {"grid: {gamma: [0, 1, 1]}\n", "grid.gamma", "allowed here: alpha, beta"},
      {"convention: A3\n", "convention", "A1 | A2"},
      {"mounting: {Q: [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}\n", "mounting.Q", "rotation"},
      {"mounting: {Q: [[1, 0, 0], [0, 1, 0]]}\n", "mounting.Q", "3 rows of 3 numbers"},
      {"mounting: {Q: [[1, 0, 0], [0, 1], [0, 0, 1]]}\n", "mounting.Q", "3 rows of 3 numbers; row 2 is"},
      {"mounting: {Q: [[1, 0, 0], [0, 1, 0], [0, x, 1]]}\n", "mounting.Q", "3 rows of 3 numbers; row 3 is"},
      {"mounting: {Q: [[1, 0, 0], [0, .inf, 0], [0, 0, 1]]}\n", "mounting.Q", "3 rows of 3 numbers; row 2 is"},
      {"bounds: {v_max: [0.1, 0.1]}\n", "bounds.v_max", "3 numbers"},
      {"bounds: {u_max: {\"12\": x}}\n", "bounds.u_max.12", "a number"},
      {"bounds: {u_max: {\"21\": 0.1}}\n", "bounds.u_max.21", "12, 13, 23"},
      {"sigma: -1\n", "sigma", "in [1e-15, 1]"},
      {"solver: {kind: cplex}\n", "solver.kind", "clp | ipopt"},
  };
  for (const auto& b : cases) {
    INFO(b.yaml);
    try {
      PlanOptions::FromYaml(config::Section::LoadString(b.yaml, "bad.yaml"));
      FAIL("accepted a bad configuration");
    } catch (const config::ConfigError& e) {
      const std::string m = e.what();
      INFO(m);
      CHECK(m.find("bad.yaml") != std::string::npos);
      CHECK(m.find(std::string("'") + b.key + "'") != std::string::npos);
      CHECK(m.find(b.allowed) != std::string::npos);
    }
  }
}

TEST_CASE("a grid without an admissible point for some group is reported, not solved") {
  PlanOptions o;
  o.grid.alpha = {90, 90, 1};  // alpha = 90°: accelerometer 3 sees no gravity
  o.grid.beta = {0, 360, 10};
  const Plan plan = ComputePlan(o);
  CHECK(!plan.summary.ok);
  CHECK(plan.summary.message.find("group 3") != std::string::npos);
}

TEST_CASE("standcal plan writes plan.yaml and admissible.svg, bad config exits 2") {
  const auto dir = std::filesystem::temp_directory_path() / ("standcal-plan-test-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream cfg(dir / "coarse.yaml");
    cfg << "grid: {alpha: [0, 360, 10], beta: [0, 360, 10]}\nbounds: {v_max: [0.01, 0, 0]}\nconvention: A2\n";
  }
  const std::string cmd = std::string(STANDCAL_BINARY) + " plan --config " + (dir / "coarse.yaml").string() +
                          " --out " + (dir / "out").string() + " > " + (dir / "log").string() + " 2>&1";
  REQUIRE(std::system(cmd.c_str()) == 0);
  const YAML::Node plan = YAML::LoadFile((dir / "out" / "plan.yaml").string());
  CHECK(plan["targets"].size() == 18);
  CHECK(plan["convention"].as<std::string>() == "A2");
  std::ifstream svg(dir / "out" / "admissible.svg");
  std::string text((std::istreambuf_iterator<char>(svg)), {});
  CHECK(text.find("<svg") == 0);
  CHECK(text.find("Accelerometer 3") != std::string::npos);

  {
    std::ofstream cfg(dir / "bad.yaml");
    cfg << "grid: {alpha: [0, 360, 0]}\n";
  }
  const std::string bad = std::string(STANDCAL_BINARY) + " plan --config " + (dir / "bad.yaml").string() + " --out " +
                          (dir / "out2").string() + " > " + (dir / "log2").string() + " 2>&1";
  const int status = std::system(bad.c_str());
  CHECK(WEXITSTATUS(status) == 2);
  std::ifstream log(dir / "log2");
  std::string msg((std::istreambuf_iterator<char>(log)), {});
  CHECK(msg.find("bad.yaml") != std::string::npos);
  CHECK(msg.find("grid.alpha") != std::string::npos);
  std::filesystem::remove_all(dir);
}
