// The guarantee end to end (docs/estimator.md §Estimates from measurements):
// the real `standcal` binary and the simulator, blocks whose errors lie inside
// the a-priori bounds — near the bounds, MEMS-size scale errors — complete
// with every estimate and every a-posteriori interval holding the truth; a
// frozen or saturated converter during a dwell never reaches the estimates.
#include <catch2/catch.hpp>

#include "e2e_util.hpp"

using namespace e2e;

namespace {

struct Outcome {
  int exit_code = -1;
  YAML::Node report;
  std::string log;
};

Outcome Run(const std::string& name, const std::function<void(YAML::Node&)>& edit) {
  const fs::path dir = TempDir("guarantee-" + name);
  const fs::path config = WriteConfig(dir, [&](YAML::Node& c) {
    c["hardware"]["simulator"]["time_scale"] = 200;
    edit(c);
  });
  const fs::path data = dir / "data";
  Outcome o;
  o.exit_code = WaitExit(Spawn({"run", "--config", config.string(), "--data-dir", data.string()}, dir / "log"), 240);
  o.log = ReadFile(dir / "log");
  const fs::path run = RunDir(data);
  if (!run.empty() && fs::exists(run / "report.yaml")) o.report = YAML::LoadFile((run / "report.yaml").string());
  fs::remove_all(dir);
  return o;
}

void SetBlock(YAML::Node& c, const std::vector<double>& gamma_plus, const std::vector<double>& gamma_minus,
              double misalignment, const std::vector<double>& vartheta, const std::vector<double>& stand) {
  YAML::Node b = c["hardware"]["simulator"]["block"];
  b["gamma_plus"] = gamma_plus;
  b["gamma_minus"] = gamma_minus;
  b["gamma_offdiag"]["21"] = misalignment;
  b["gamma_offdiag"]["31"] = -misalignment;
  b["gamma_offdiag"]["32"] = 0.8 * misalignment;
  b["vartheta"] = vartheta;
  YAML::Node s = c["hardware"]["simulator"]["stand"];
  s["kappa"] = stand[0];
  s["alpha_star"] = stand[1];
  s["epsilon"] = stand[2];
  s["dalpha"] = stand[3];
  s["dbeta"] = stand[4];
}

// A MEMS block: scale errors of 5 %, asymmetric, and moderate misalignments.
void SetMems5(YAML::Node& c) {
  SetBlock(c, {5.0e-2, -4.5e-2, 4.8e-2}, {4.9e-2, -4.6e-2, 4.7e-2}, 2.0e-3, {2.0e-3, -2.0e-3, 1.5e-3},
           {2.0e-3, -1.0e-3, 2.0e-3, 1.0e-3, -5.0e-4});
}

// Completed, exit 0, and every estimate (and a-posteriori interval) holds the truth.
void ExpectGuaranteeHeld(const Outcome& o) {
  INFO(o.log);
  REQUIRE(o.exit_code == 0);
  REQUIRE(o.report["metadata"]["state"].as<std::string>() == "completed");
  REQUIRE(o.report["consistency"]["checked"].as<bool>());
  CHECK(o.report["consistency"]["consistent"].as<bool>());
  CHECK(o.report["consistency"]["ratio"].as<double>() <= 1.0);
  CHECK(o.report["fine_stage"]["converged"].as<bool>());
  REQUIRE(o.report["parameters"].size() == 18);
  for (const auto& p : o.report["parameters"]) {
    const std::string name = p["name"].as<std::string>();
    INFO(name);
    REQUIRE(p["truth"]);
    const double truth = p["truth"].as<double>();
    CHECK(std::abs(p["estimate"].as<double>() - truth) <= p["guaranteed_error"].as<double>());
    REQUIRE(p["a_posteriori"]);
    CHECK(std::abs(p["a_posteriori"]["estimate"].as<double>() - truth) <= p["a_posteriori"]["half_width"].as<double>());
  }
}

// A dwell failed its checks for `reason` and its position was measured again:
// the report (its checks, and the estimates above) uses the passing attempt.
void ExpectDwellRejected(const Outcome& o, const std::string& reason) {
  CHECK(o.report["checks"]["positions_remeasured"].as<int>() >= 1);
  CHECK(o.report["checks"]["positions_failed"].as<int>() == 0);
  CHECK(o.log.find(reason) != std::string::npos);
}

}  // namespace

TEST_CASE("guarantee: a navigation-grade block with errors near the a-priori bounds", "[e2e][guarantee][long]") {
  ExpectGuaranteeHeld(Run("near-bounds", [](YAML::Node& c) {
    SetBlock(c, {4.0e-3, -3.8e-3, 4.2e-3}, {3.7e-3, -4.1e-3, 3.9e-3}, 3.0e-3, {2.5e-3, -3.0e-3, 2.0e-3},
             {3.5e-3, -1.5e-3, 3.0e-3, 2.0e-3, -1.0e-3});
  }));
}

TEST_CASE("guarantee: a MEMS block with 5 % scale errors", "[e2e][guarantee][long]") {
  ExpectGuaranteeHeld(Run("mems5", [](YAML::Node& c) {
    SetMems5(c);
    c["hardware"]["simulator"]["block"]["bias"] = std::vector<double>{0.3, -0.4, 0.25};  // ~0.04 g
  }));
}

TEST_CASE("guarantee: a frozen converter during a dwell of a 2 % block never reaches the estimates",
          "[e2e][guarantee][long]") {
  const Outcome o = Run("frozen-mems2", [](YAML::Node& c) {
    SetBlock(c, {2.0e-2, -1.8e-2, 2.1e-2}, {1.9e-2, -2.0e-2, 2.05e-2}, 2.0e-3, {2.0e-3, -2.0e-3, 1.5e-3},
             {2.0e-3, -1.0e-3, 2.0e-3, 1.0e-3, -5.0e-4});
    c["hardware"]["simulator"]["faults"]["adc_hold_next_position_ms"] = 20000;
  });
  ExpectGuaranteeHeld(o);
  ExpectDwellRejected(o, "frozen converter");
}

TEST_CASE("guarantee: a frozen converter during a dwell of a small-error block never reaches the estimates",
          "[e2e][guarantee]") {
  const Outcome o =
      Run("frozen", [](YAML::Node& c) { c["hardware"]["simulator"]["faults"]["adc_hold_next_position_ms"] = 20000; });
  ExpectGuaranteeHeld(o);
  ExpectDwellRejected(o, "frozen converter");
}

TEST_CASE("guarantee: a saturated converter during a dwell of a 5 % block never reaches the estimates",
          "[e2e][guarantee][long]") {
  const Outcome o = Run("saturated", [](YAML::Node& c) {
    SetMems5(c);
    c["hardware"]["simulator"]["faults"]["adc_saturate_next_position_ms"] = 20000;
  });
  ExpectGuaranteeHeld(o);
  ExpectDwellRejected(o, "saturated");
}

TEST_CASE("guarantee: data inconsistent with sigma never end completed, with or without the coarse stage",
          "[e2e][guarantee][long]") {
  for (bool mems : {false, true}) {
    INFO((mems ? "5 % scale errors (coarse stage applied)" : "small errors"));
    const Outcome o = Run(mems ? "inconsistent-mems" : "inconsistent", [&](YAML::Node& c) {
      if (mems) SetMems5(c);
      // One position's dwell offset by 500 µg on every accelerometer: steady,
      // so no per-position check can see it; only the consistency test can.
      c["hardware"]["simulator"]["faults"]["offset_next_position_ug"] = 500;
      c["run"]["consistency_remeasure"] = 0;
    });
    INFO(o.log);
    CHECK(o.exit_code == 1);
    REQUIRE(o.report["metadata"]);
    CHECK(o.report["metadata"]["state"].as<std::string>() == "failed");
    CHECK(o.report["consistency"]["ratio"].as<double>() > 1.0);
    CHECK(o.log.find("inconsistent with sigma") != std::string::npos);
  }
}

TEST_CASE("guarantee: a sigma below the white noise of one dwell is refused with the reason", "[e2e][guarantee]") {
  const Outcome o = Run("sigma-below-noise", [](YAML::Node& c) { c["sigma"] = 2.0e-7; });
  INFO(o.log);
  CHECK(o.exit_code == 1);
  CHECK(o.log.find("sigma must cover at least the white noise of each averaged reading") != std::string::npos);
  CHECK(o.log.find("completed:") == std::string::npos);
}
