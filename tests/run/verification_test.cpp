// Verification positions (verify.positions, docs/calibration.md §8): measured
// after the plan like every position, never estimated from, and the run's own
// calibration checked there against the stand's specific force.
#include <cmath>

#include "runloop_util.hpp"
#include "standcal/estimator/model.hpp"
#include "standcal/planning/verification_positions.hpp"

using namespace runloop;
using namespace standcal::settings;
using namespace standcal::store;
using namespace standcal::planning;
using namespace standcal::run;

namespace {

constexpr int kPlanPositions = 52;  // the base configuration's per-target union
constexpr int kVerify = 6;

// The angle between the nominal gravity directions of two stand positions, degrees.
double DirectionAngleDeg(double a1, double b1, double a2, double b2) {
  const double r = M_PI / 180;
  const Eigen::Vector3d m1 = estimator::NominalForce(a1 * r, b1 * r), m2 = estimator::NominalForce(a2 * r, b2 * r);
  return std::atan2(m1.cross(m2).norm(), m1.dot(m2)) / r;
}

// A 2 000 µg offset on every accelerometer from the first verification
// position's move on: constant over each dwell (every position check passes)
// and never seen by the estimator, which has all its data by then.
void OffsetOnVerificationPositions(Harness& h) {
  h.on_step = [&h, applied = false](RunStep step, int position) mutable {
    if (step == RunStep::kMove && position >= kPlanPositions && !applied) {
      h.parts.rig->rig().ApplyKnob(115, 2000);  // offset_ug (docs/simulator.md)
      applied = true;
    }
  };
}

std::string ConfigErrorOf(const std::string& verify_yaml) {
  const std::string text =
      "grid: {alpha: [0, 360, 20], beta: [0, 360, 20]}\nsigma: 2.0e-5\nrun: {g_model: 9.81}\n" + verify_yaml;
  try {
    (void)ParseDaemonConfig(text, "bench.yaml");
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("verify.positions 6: six residuals inside their bounds, the run completes, estimates as without them",
          "[runloop][verification]") {
  Harness plain;
  const RunSummary s0 = plain.Run();
  REQUIRE(s0.completed);

  Harness h;
  h.yaml["verify"]["positions"] = kVerify;
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  CHECK(s.positions_total == kPlanPositions + kVerify);
  CHECK(s.positions_measured_now == kPlanPositions + kVerify);

  // Stored after the plan's positions, measured last, away from every plan position.
  auto store = h.Store();
  const auto planned = store.Plan().value();
  REQUIRE(planned.size() == size_t(kPlanPositions + kVerify));
  for (int i = kPlanPositions; i < kPlanPositions + kVerify; ++i) {
    CHECK(planned[size_t(i)].index == i);
    for (int j = 0; j < kPlanPositions; ++j)
      CHECK(DirectionAngleDeg(planned[size_t(i)].alpha_deg, planned[size_t(i)].beta_deg, planned[size_t(j)].alpha_deg,
                              planned[size_t(j)].beta_deg) >= kVerificationMinSeparationDeg);
  }
  const auto attempts = h.Attempts();
  for (size_t k = 0; k < size_t(kVerify); ++k) CHECK(attempts[attempts.size() - 1 - k].index >= kPlanPositions);

  const YAML::Node report = h.Report();
  CHECK(report["metadata"]["state"].as<std::string>() == "completed");
  const YAML::Node v = report["verification"];
  REQUIRE(v);
  CHECK(v["positions"].as<int>() == kVerify);
  CHECK(v["pass"].as<bool>());
  CHECK(v["unit"].as<std::string>() == "m/s2");
  REQUIRE(v["points"].size() == size_t(kVerify));
  for (const auto& p : v["points"]) {
    INFO("position " << p["index"].as<int>());
    CHECK(p["index"].as<int>() >= kPlanPositions);
    CHECK(p["pass"].as<bool>());
    const double r = p["residual_norm"].as<double>(), b = p["bound_norm"].as<double>();
    CHECK(r > 0);
    CHECK(r <= b);
    // Not vacuous: the bound is a few hundred µg (σ·ĝ ≈ 2e-4 m/s²), far below ĝ.
    CHECK(b < 5e-3);
    for (size_t k = 0; k < 3; ++k) CHECK(std::abs(p["residual"][k].as<double>()) <= p["bound"][k].as<double>());
    // The compensated force is gravity: magnitude ĝ.
    const double gx = p["compensated"][0].as<double>(), gy = p["compensated"][1].as<double>(),
                 gz = p["compensated"][2].as<double>();
    CHECK(std::abs(std::sqrt(gx * gx + gy * gy + gz * gz) - 9.81) < 5e-3);
  }
  CHECK(h.EventsWith("verification: 6 of 6 verification positions inside their bounds").size() == 1);
  CHECK(fs::exists(h.RunDir() / "calibration.yaml"));
  // The predicted bench time covers the verification positions.
  CHECK(report["bench_time"]["predicted"]["positions"].as<int>() == kPlanPositions + kVerify);
  CHECK(report["bench_time"]["predicted"]["total_s"].as<double>() >
        plain.Report()["bench_time"]["predicted"]["total_s"].as<double>());
  // The HTML has the table.
  std::ifstream html(h.RunDir() / "report.html");
  const std::string page((std::istreambuf_iterator<char>(html)), std::istreambuf_iterator<char>());
  CHECK(Contains(page, "<h2>Verification</h2>"));
  CHECK(Contains(page, "Overall: <span class=\"pass\">PASS"));

  // No estimate uses them: every number identical to the run without verification.
  const YAML::Node a = plain.Report()["parameters"], b = report["parameters"];
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    INFO(a[i]["name"].as<std::string>());
    CHECK(a[i]["estimate"].as<double>() == b[i]["estimate"].as<double>());
    CHECK(a[i]["guaranteed_error"].as<double>() == b[i]["guaranteed_error"].as<double>());
  }
  CHECK(!plain.Report()["verification"]);
}

TEST_CASE("a block offset only on the verification positions fails the verification and the run, naming the positions",
          "[runloop][verification]") {
  Harness h;
  h.yaml["verify"]["positions"] = kVerify;
  OffsetOnVerificationPositions(h);
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  CHECK_FALSE(s.completed);
  CHECK(s.state == RunState::kFailed);
  CHECK(Contains(s.message, "verification failed at 6 of 6 verification positions"));
  CHECK(Contains(s.message, "position " + std::to_string(kPlanPositions + 1) + ": |residual| "));
  CHECK(Contains(s.message, "cannot be trusted"));
  CHECK(h.Store().Metadata()->state == RunState::kFailed);
  const YAML::Node report = h.Report();
  CHECK(report["metadata"]["state"].as<std::string>() == "failed");
  CHECK(Contains(report["metadata"]["failure_reason"].as<std::string>(), "verification failed"));
  CHECK_FALSE(report["verification"]["pass"].as<bool>());
  for (const auto& p : report["verification"]["points"]) {
    CHECK_FALSE(p["pass"].as<bool>());
    CHECK(p["residual_norm"].as<double>() > p["bound_norm"].as<double>());
  }
  // Every plan position was clean: the estimates still hold, yet nothing is delivered.
  CHECK(EstimatesInsideBounds(report) == 18);
  CHECK_FALSE(fs::exists(h.RunDir() / "calibration.yaml"));
}

TEST_CASE("a run killed at a verification position resumes and finishes them", "[runloop][verification][crash]") {
  Harness h;
  h.yaml["verify"]["positions"] = kVerify;
  h.on_step = [](RunStep step, int position) {
    if (step == RunStep::kAcquire && position == kPlanPositions + 2) Harness::Crash();
  };
  CHECK(h.RunInChild() == 99);
  const size_t stored_before = h.Store().CompletedPositions()->size();
  CHECK(stored_before == size_t(kPlanPositions + 2));
  h.on_step = nullptr;
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  CHECK(h.RunDirs() == 1);
  CHECK(s.positions_resumed == kPlanPositions + 2);
  CHECK(s.positions_measured_now == kVerify - 2);
  const YAML::Node v = h.Report()["verification"];
  CHECK(v["pass"].as<bool>());
  CHECK(v["points"].size() == size_t(kVerify));
}

TEST_CASE("verify: configuration errors name the file, the key and what is allowed",
          "[runloop][verification][config]") {
  CHECK(ConfigErrorOf("").empty());
  CHECK(ConfigErrorOf("verify: {positions: 0}\n").empty());
  CHECK(ConfigErrorOf("verify: {positions: 64}\n").empty());
  const std::string not_map = ConfigErrorOf("verify: 6\n");
  CHECK(Contains(not_map, "bench.yaml"));
  CHECK(Contains(not_map, "verify"));
  CHECK(Contains(not_map, "mapping"));
  const std::string too_many = ConfigErrorOf("verify: {positions: 65}\n");
  CHECK(Contains(too_many, "bench.yaml"));
  CHECK(Contains(too_many, "verify.positions"));
  CHECK(Contains(too_many, "64"));
  const std::string negative = ConfigErrorOf("verify: {positions: -1}\n");
  CHECK(Contains(negative, "verify.positions"));
  CHECK(Contains(negative, "0"));
  const std::string not_int = ConfigErrorOf("verify: {positions: six}\n");
  CHECK(Contains(not_int, "verify.positions"));
  CHECK(Contains(not_int, "integer"));
  const std::string unknown = ConfigErrorOf("verify: {position: 6}\n");
  CHECK(Contains(unknown, "bench.yaml"));
  CHECK(Contains(unknown, "verify.position"));
  CHECK(Contains(unknown, "positions"));  // what is allowed
  CHECK(ParseDaemonConfig("grid: {alpha: [0, 360, 20], beta: [0, 360, 20]}\nsigma: 2.0e-5\nrun: {g_model: 9.81}\n"
                          "verify: {positions: 6}\n",
                          "bench.yaml")
            .verify.positions == 6);
}

TEST_CASE("verification positions: deterministic, spread, refused when they cannot keep their distance",
          "[runloop][verification]") {
  estimator::Grid grid;
  grid.alpha = {0, 360, 20};
  grid.beta = {0, 360, 20};
  std::vector<estimator::PlanPosition> plan(3);
  plan[0].alpha_deg = 0;
  plan[1].alpha_deg = 90, plan[1].beta_deg = 0;
  plan[2].alpha_deg = 90, plan[2].beta_deg = 90;
  const estimator::MotionOptions motion;
  const VerificationPositions a = ChooseVerificationPositions(grid, plan, 6, motion);
  const VerificationPositions b = ChooseVerificationPositions(grid, plan, 6, motion);
  REQUIRE(a.error.empty());
  REQUIRE(a.positions.size() == 6);
  CHECK(a.positions == b.positions);
  // Spread: with three plan directions on the axes the six are far from them and from each other.
  CHECK(a.min_separation_deg > 40);
  for (size_t i = 0; i < a.positions.size(); ++i) {
    for (const auto& p : plan)
      CHECK(DirectionAngleDeg(a.positions[i].first, a.positions[i].second, p.alpha_deg, p.beta_deg) >=
            a.min_separation_deg - 1e-9);
    for (size_t j = 0; j < i; ++j)
      CHECK(DirectionAngleDeg(a.positions[i].first, a.positions[i].second, a.positions[j].first,
                              a.positions[j].second) >= a.min_separation_deg - 1e-9);
  }
  // A 90° grid has 6 directions: 3 plan, 3 left.
  estimator::Grid coarse;
  coarse.alpha = {0, 360, 90};
  coarse.beta = {0, 360, 90};
  const VerificationPositions c = ChooseVerificationPositions(coarse, plan, 4, motion);
  CHECK(Contains(c.error, "only 3 of 4 verification positions"));
  CHECK(ChooseVerificationPositions(coarse, plan, 3, motion).error.empty());
}
