// Accuracy-driven runs (`accuracy:`, docs/estimator.md §Accuracy-driven runs)
// on the fake backend: the noise is characterised on the simulated block, the
// dwell is chosen, and the run's data test the σ it derived.
#include <cmath>

#include "runloop_util.hpp"

using namespace runloop;

namespace {
// The demo's dwell (10 s) and σ (2e-5) on the base grid: "a default run".
YAML::Node DefaultRun() {
  YAML::Node c = BaseYaml();
  c["run"]["dwell_s"] = 10.0;
  return c;
}
}  // namespace

TEST_CASE("accuracy set to a default run's errors: met in less predicted bench time, truth inside every bound",
          "[runloop][accuracy]") {
  Harness base;
  base.yaml = DefaultRun();
  const RunSummary b = base.Run();
  INFO(b.BriefReport());
  REQUIRE(b.completed);
  const YAML::Node base_report = base.Report();
  const double base_time = base_report["bench_time"]["predicted"]["total_s"].as<double>();

  Harness h;
  h.yaml = DefaultRun();
  h.yaml.remove("sigma");
  std::map<std::string, double> required;
  for (const auto& p : base_report["parameters"]) {
    required[p["name"].as<std::string>()] = p["guaranteed_error"].as<double>();
    h.yaml["accuracy"][p["name"].as<std::string>()] = p["guaranteed_error"].as<double>();
  }
  REQUIRE(required.size() == 18);
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  const YAML::Node report = h.Report();
  CHECK(EstimatesInsideBounds(report) == 18);
  for (const auto& p : report["parameters"]) {
    INFO(p["name"].as<std::string>());
    CHECK(p["guaranteed_error"].as<double>() <= required.at(p["name"].as<std::string>()));
  }
  CHECK(report["accuracy"]["all_met"].as<bool>());
  CHECK(report["bench_time"]["predicted"]["total_s"].as<double>() < base_time);
  // The run used the chosen dwell and σ, and kept the choice.
  const YAML::Node chosen = report["accuracy"]["run"]["candidates"][report["accuracy"]["run"]["chosen"].as<int>()];
  CHECK(chosen["dwell_s"].as<double>() < 10.0);
  CHECK(report["metadata"]["sigma"].as<double>() == Approx(chosen["sigma"].as<double>()).epsilon(1e-12));
  CHECK(fs::exists(h.RunDir() / "accuracy.yaml"));
  // The dwells 4 … 30 s of one plan and its shortest dwell meeting every requirement, chosen.
  CHECK(report["accuracy"]["run"]["candidates"].size() == 8);
  CHECK(chosen["dwell_search"].as<std::string>() == "shortest");
  double ladder_best = INFINITY;
  for (const auto& c : report["accuracy"]["run"]["candidates"])
    if (c["feasible"].as<bool>() && c["dwell_search"].as<std::string>() == "ladder")
      ladder_best = std::min(ladder_best, c["dwell_s"].as<double>());
  CHECK(chosen["dwell_s"].as<double>() <= ladder_best);
  // Every candidate's bench time counts the noise characterisation (120 s by default).
  CHECK(chosen["characterisation_s"].as<double>() == 120);
  CHECK(chosen["bench_time_s"].as<double>() ==
        Approx(report["bench_time"]["predicted"]["total_s"].as<double>() + 120).epsilon(1e-9));
  CHECK(report["bench_time"]["characterisation_s"].as<double>() == 120);
  CHECK(YAML::LoadFile((h.RunDir() / "bench_time.yaml").string())["characterisation_s"].as<double>() == 120);
}

TEST_CASE("an unreachable accuracy is refused before the first move, naming the parameter and the best value",
          "[runloop][accuracy]") {
  Harness h;
  h.yaml.remove("sigma");
  h.yaml["accuracy"]["biases"] = 1.0e-8;
  h.yaml["accuracy"]["scale_factors"] = 1.0;  // met by any run: not named
  bool moved = false;
  h.on_step = [&](RunStep step, int) { moved = moved || step == RunStep::kMove; };
  const RunSummary s = h.Run();
  INFO(s.message);
  CHECK_FALSE(s.completed);
  CHECK_FALSE(moved);
  CHECK(s.positions_measured_now == 0);
  CHECK(h.RunDirs() == 0);
  CHECK_THAT(s.message, Catch::Contains("unreachable") && Catch::Contains("w1 requires 1e-08, the best reachable is") &&
                            Catch::Contains("w3 requires") && !Catch::Contains("U11_plus"));
}

TEST_CASE("an accuracy-driven run tries a joint plan per tolerance and runs the one it chose",
          "[runloop][accuracy][long]") {
  Harness h;
  h.yaml.remove("sigma");
  h.yaml["plan"]["joint"] = true;
  // Seconds, not minutes, for the tolerance-0.1 plan on this grid (the
  // search's stage limits; the plan is re-solved and proved either way).
  h.yaml["plan"]["exchange_time_limit_s"] = 0.5;
  h.yaml["plan"]["milp_time_limit_s"] = 0.5;
  h.yaml["plan"]["restarts"] = 4;
  h.yaml["accuracy"]["stand_angles"] = 1.0e-4;
  h.yaml["accuracy"]["tolerances"] = std::vector<double>{0.0, 0.1};
  h.yaml["accuracy"]["dwell_s"] = std::vector<double>{4.0, 10.0};
  h.edit = [](DaemonConfig& c) { c.plan_from_file.reset(); };  // plan per tolerance, not the base plan file
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  const YAML::Node a = h.Report()["accuracy"]["run"];
  REQUIRE(a["candidates"].size() == 4);
  const YAML::Node chosen = a["candidates"][a["chosen"].as<int>()];
  // A loose requirement: the shortest run (fewest positions, shortest dwell) wins.
  CHECK(chosen["dwell_s"].as<double>() == 4.0);
  CHECK(chosen["tolerance"].as<double>() == 0.1);
  CHECK(chosen["positions"].as<int>() < a["candidates"][0]["positions"].as<int>());
  CHECK(s.positions_total == chosen["positions"].as<int>());
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}
