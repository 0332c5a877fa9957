// The simulator's exact model (MODEL.md §8) against the estimator's linear
// model (§2–3), the truth it writes, and the config loader.
#include <yaml-cpp/yaml.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "standcal/config/section.hpp"
#include "standcal/estimator/measurement_model.hpp"
#include "standcal/estimator/model.hpp"
#include "standcal/sim/exact_model.hpp"
#include "standcal/sim/options.hpp"

using namespace standcal;
using sim::TrueErrors;

namespace {

TrueErrors RandomErrors(std::mt19937_64& rng, double size, bool random_q, sim::GammaStructure structure) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), ang(0, 2 * M_PI);
  TrueErrors e;
  e.kappa = size * u(rng);
  e.alpha_star = size * u(rng);
  e.epsilon = size * u(rng);
  e.dalpha = size * u(rng);
  e.dbeta = size * u(rng);
  for (int p = 0; p < 3; ++p) {
    e.gamma_plus(p) = size * u(rng);
    e.gamma_minus(p) = size * u(rng);
    e.vartheta(p) = size * u(rng);
    for (int j = 0; j < 3; ++j)
      if (p != j) e.gamma_offdiag(p, j) = size * u(rng);
  }
  if (structure == sim::GammaStructure::kLower)
    e.gamma_offdiag(0, 1) = e.gamma_offdiag(0, 2) = e.gamma_offdiag(1, 2) = 0;
  if (structure == sim::GammaStructure::kSymmetric)
    for (int p = 0; p < 3; ++p)
      for (int j = p + 1; j < 3; ++j) e.gamma_offdiag(p, j) = e.gamma_offdiag(j, p);
  e.g = 9.81 + 0.01 * u(rng);
  e.g_model = e.g * (1 + size * u(rng));
  for (int p = 0; p < 3; ++p) e.bias(p) = size * e.g * u(rng);
  if (random_q) e.Q = estimator::MountingFromAngles(ang(rng), ang(rng), ang(rng));
  return e;
}

// max |z_exact − Regressors · x̄| over random errors of `size` and random angles.
double MaxLinearisationError(double size, bool random_q, uint64_t seed, double* max_z = nullptr) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ang(0, 2 * M_PI);
  double worst = 0, zmax = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const TrueErrors e = RandomErrors(rng, size, random_q, sim::GammaStructure::kGeneral);
    const estimator::Vector18 x = sim::TrueParameterVector(e);
    for (int k = 0; k < 20; ++k) {
      const double a = ang(rng), b = ang(rng);
      const Eigen::Vector3d z = sim::ExactMeasurement(e, a, b);
      const Eigen::Vector3d zl = estimator::Regressors(e.Q, a, b) * x;
      worst = std::max(worst, (z - zl).cwiseAbs().maxCoeff());
      zmax = std::max(zmax, z.cwiseAbs().maxCoeff());
    }
  }
  if (max_z) *max_z = zmax;
  return worst;
}

}  // namespace

TEST_CASE("exact model agrees with the linear model to second order", "[sim][model]") {
  // Every one of the 26 error parameters drawn uniformly in [−s, s]: the
  // residual is ≤ 7.9e-6 at s = 1e-3 (many cross terms of ~s²/2 each add up).
  // Drawn in [−s/2, s/2] it is ≤ 2e-6, MODEL.md §8's "≤ 3e-6 (4e-8)".
  for (bool random_q : {false, true}) {
    for (double spread : {1.0, 0.5}) {
      INFO("random Q: " << random_q << ", parameters in ±" << spread << "·s");
      double z3 = 0, z4 = 0;
      const double e3 = MaxLinearisationError(spread * 1e-3, random_q, 11, &z3);
      const double e4 = MaxLinearisationError(spread * 1e-4, random_q, 12, &z4);
      INFO("max error at s = 1e-3: " << e3 << ", at 1e-4: " << e4 << "; max |z| " << z3 << ", " << z4);
      // The measurement itself is first order (so the check is not vacuous) …
      CHECK(z3 > 2e-3 * spread);
      CHECK(z4 > 2e-4 * spread);
      // … and the residual is second order.
      CHECK(e3 <= (spread == 1.0 ? 1e-5 : 3e-6));
      CHECK(e4 <= (spread == 1.0 ? 1e-7 : 4e-8));
      // Quadratic scaling: ten times smaller errors, ~100 times smaller residual.
      CHECK(e3 / e4 > 50);
      CHECK(e3 / e4 < 200);
    }
  }
}

TEST_CASE("exact model: zero errors give the nominal readings", "[sim][model]") {
  TrueErrors e;
  e.g = e.g_model = 9.8;
  for (double a : {0.0, 0.7, 2.0, 4.0})
    for (double b : {0.0, 1.1, 3.5}) {
      const Eigen::Vector3d f = sim::ExactReading(e, a, b);
      const Eigen::Vector3d m = estimator::NominalForce(a, b) * 9.8;
      CHECK((f - m).norm() < 1e-12);
    }
  // At α = 0 accelerometer 3 reads +1 g; the bias appears as is.
  e.bias = Eigen::Vector3d(0.01, -0.02, 0.03);
  const Eigen::Vector3d f0 = sim::ExactReading(e, 0, 0);
  CHECK(f0(2) == Approx(9.8 + 0.03).epsilon(1e-12));
  CHECK(f0(0) == Approx(0.01).margin(1e-12));
}

TEST_CASE("exact model: the encoder relation of MODEL.md §8", "[sim][model]") {
  TrueErrors e;
  e.dalpha = 2e-3;
  e.alpha_star = -1e-3;
  e.dbeta = 5e-4;
  CHECK(sim::TurnedAlpha(e, 1.0) == Approx(1.0 - 2e-3 - 1e-3));
  CHECK(sim::TurnedBeta(e, 1.0) == Approx(1.0 - 5e-4));
  CHECK(sim::AlphaReading(e, sim::TurnedAlpha(e, 0.3)) == Approx(0.3));
  CHECK(sim::BetaReading(e, sim::TurnedBeta(e, 0.3)) == Approx(0.3));
  // The block sees the turned angle: accelerometer 3 reads g cos(α̃ − Δα + α*).
  const double reading = sim::ExactReading(e, M_PI / 2, 0)(2);
  CHECK(reading == Approx(e.g * std::cos(M_PI / 2 - 2e-3 - 1e-3)).epsilon(1e-9));
}

// The exact truth, recomputed here with quaternions (an independent route):
// θ is the rotation vector of exp(−[ϑ]ₓ)·exp(Δβ[Qe₃]ₓ) = the active rotation
// by −ϑ followed by +Δβ·Qe₃.
Eigen::Vector3d CompositeTheta(const TrueErrors& e) {
  const auto active = [](const Eigen::Vector3d& phi) {
    return phi.norm() == 0 ? Eigen::Quaterniond::Identity()
                           : Eigen::Quaterniond(Eigen::AngleAxisd(phi.norm(), phi.normalized()));
  };
  const Eigen::AngleAxisd aa(active(-e.vartheta) * active(e.dbeta * e.Q.col(2)));
  return -aa.angle() * aa.axis();
}

TEST_CASE("truth: A1 targets are the exact parameters for a lower-triangular Gamma", "[sim][truth]") {
  std::mt19937_64 rng(5);
  for (bool random_q : {false, true}) {
    const TrueErrors e = RandomErrors(rng, 1e-3, random_q, sim::GammaStructure::kLower);
    const sim::Truth t = sim::ComputeTruth(e);
    using estimator::Convention;
    const auto A1 = Convention::kA1;
    const Eigen::Vector3d theta = CompositeTheta(e);
    const double k = e.g / e.g_model;
    CHECK(t.Target(A1, "kappa").value() == Approx(e.kappa).margin(1e-15));
    CHECK(t.Target(A1, "dalpha_minus_alpha_star").value() == Approx(e.dalpha - e.alpha_star).margin(1e-15));
    CHECK(t.Target(A1, "epsilon").value() == Approx(e.epsilon).margin(1e-15));
    CHECK(t.Target(A1, "theta3").value() == Approx(theta(2)).margin(1e-14));
    CHECK(t.Target(A1, "theta2").value() == Approx(theta(1)).margin(1e-14));
    CHECK(t.Target(A1, "theta1").value() == Approx(theta(0)).margin(1e-14));
    CHECK(t.Target(A1, "Gamma21").value() == Approx(k * e.gamma_offdiag(1, 0)).margin(1e-14));
    CHECK(t.Target(A1, "Gamma31").value() == Approx(k * e.gamma_offdiag(2, 0)).margin(1e-14));
    CHECK(t.Target(A1, "Gamma32").value() == Approx(k * e.gamma_offdiag(2, 1)).margin(1e-14));
    const char* plus[] = {"U11_plus", "U22_plus", "U33_plus"};
    const char* minus[] = {"U11_minus", "U22_minus", "U33_minus"};
    const char* w[] = {"w1", "w2", "w3"};
    for (int p = 0; p < 3; ++p) {
      CHECK(t.Target(A1, plus[p]).value() == Approx(k * (1 + e.gamma_plus(p)) - 1).margin(1e-14));
      CHECK(t.Target(A1, minus[p]).value() == Approx(k * (1 + e.gamma_minus(p)) - 1).margin(1e-14));
      CHECK(t.Target(A1, w[p]).value() == Approx(e.bias(p) / e.g_model).margin(1e-15));
    }
    // MODEL.md §8's first-order truth is kept beside it and differs only at second order.
    const Eigen::Vector3d theta1 = e.vartheta - e.dbeta * e.Q.col(2);
    const double dg = (e.g_model - e.g) / e.g_model;
    REQUIRE(t.first_order_a1.size() == 18);
    for (const auto& v : t.first_order_a1) {
      if (v.name == "theta3") CHECK(v.value == Approx(theta1(2)).margin(1e-15));
      if (v.name == "U11_plus") CHECK(v.value == Approx(e.gamma_plus(0) - dg).margin(1e-15));
      CHECK(std::abs(v.value - t.Target(A1, v.name).value()) < 1e-5);  // (1e-3)² × a few
    }
    CHECK(t.targets_a1.size() == 18);
    CHECK(t.parameters.size() == 18);
    CHECK_FALSE(t.Target(A1, "no_such_target").has_value());  // a value, not an exception
  }
}

TEST_CASE("truth: A2 targets are the exact parameters for a symmetric Gamma", "[sim][truth]") {
  std::mt19937_64 rng(6);
  const TrueErrors e = RandomErrors(rng, 1e-3, true, sim::GammaStructure::kSymmetric);
  const sim::Truth t = sim::ComputeTruth(e);
  const auto A2 = estimator::Convention::kA2;
  const Eigen::Vector3d theta = CompositeTheta(e);
  const double k = e.g / e.g_model;
  CHECK(t.Target(A2, "Gamma21").value() == Approx(k * e.gamma_offdiag(1, 0)).margin(1e-14));
  CHECK(t.Target(A2, "Gamma31").value() == Approx(k * e.gamma_offdiag(2, 0)).margin(1e-14));
  CHECK(t.Target(A2, "Gamma32").value() == Approx(k * e.gamma_offdiag(2, 1)).margin(1e-14));
  CHECK(t.Target(A2, "theta1").value() == Approx(theta(0)).margin(1e-14));
  CHECK(t.Target(A2, "theta2").value() == Approx(theta(1)).margin(1e-14));
  CHECK(t.Target(A2, "theta3").value() == Approx(theta(2)).margin(1e-14));
  // And A1 is *not* the physical misalignment here (the convention matters).
  CHECK(std::abs(t.Target(estimator::Convention::kA1, "Gamma21").value() - e.gamma_offdiag(1, 0)) > 1e-6);
}

TEST_CASE("truth: the exact targets reproduce the simulator's readings through the estimator's model", "[sim][truth]") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ang(0, 2 * M_PI);
  for (auto structure : {sim::GammaStructure::kLower, sim::GammaStructure::kSymmetric}) {
    const auto c = structure == sim::GammaStructure::kLower ? estimator::Convention::kA1 : estimator::Convention::kA2;
    for (int trial = 0; trial < 10; ++trial) {
      const TrueErrors e = RandomErrors(rng, trial % 2 ? 0.04 : 3e-3, trial % 3 == 0, structure);
      const estimator::ExactMeasurementModel model(c, e.Q);
      const estimator::Vector18 t = sim::ExactTargets(e, c);
      for (int s = 0; s < 20; ++s) {
        const double a = ang(rng), b = ang(rng);
        CHECK((model.Evaluate(t, a, b).z - sim::ExactMeasurement(e, a, b)).cwiseAbs().maxCoeff() < 1e-14);
      }
    }
  }
}

TEST_CASE("truth YAML round-trips through yaml-cpp", "[sim][truth]") {
  sim::SimOptions o;
  const sim::Truth t = sim::ComputeTruth(sim::ErrorsFromOptions(o));
  const YAML::Node y = YAML::Load(sim::TruthToYaml(t, {{"seed", "7"}}));
  CHECK(y["seed"].as<int>() == 7);
  CHECK(y["physical"]["kappa"].as<double>() == o.stand.kappa);
  CHECK(y["physical"]["Gamma"]["plus"][1][0].as<double>() == o.block.gamma_offdiag(1, 0));
  CHECK(y["physical"]["Gamma"]["minus"][2][2].as<double>() == o.block.gamma_minus(2));
  CHECK(y["physical"]["g_model"].as<double>() == o.gravity.g_model);
  const auto& names = estimator::ParameterNames();
  for (int i = 0; i < 18; ++i) CHECK(y["x"][names[i]].as<double>() == t.x(i));
  for (const auto& target : estimator::Targets(estimator::Convention::kA2)) {
    CHECK(y["targets_first_order"]["A2"][target.name].as<double>() == Approx(target.a.dot(t.x)).margin(1e-18));
    CHECK(y["targets"]["A2"][target.name].as<double>() == t.Target(estimator::Convention::kA2, target.name).value());
  }
  CHECK(y["targets"]["A1"].size() == 18);
}

TEST_CASE("config: keys, defaults and errors", "[sim][config]") {
  using config::ConfigError;
  using config::Section;
  const auto load = [](const std::string& text) { return sim::LoadSimOptions(Section::LoadString(text, "test.yaml")); };
  SECTION("defaults are valid") {
    CHECK(sim::SimOptions().Validate().ok());
    const auto o = load("");
    CHECK(o.modbus.transport == sim::Transport::kTcp);
    CHECK(o.block.sample_rate_hz == 100);
  }
  SECTION("a full config") {
    const auto o = load(R"(
seed: 42
time_scale: 50
modbus: {transport: rtu, unit_id: 3, baud: 57600}
stand: {kappa: 1e-4, speed_deg_s: [10, 15], accel_deg_s2: 30, controller_window_deg: 0.002}
block:
  mounting: [0, 0, 90]
  gamma_structure: symmetric
  gamma_offdiag: {"21": 0.001, "32": -0.0005}
  noise: 0.002
  drift: [0, 0, 1e-6]
  warmup: {amplitude: 0.01, tau_s: 5}
  temperature: {initial_c: 30}
gravity: {g: 9.815, g_model: 9.81}
faults: {garbage_bytes_s: 10, estop: true}
)");
    CHECK(o.seed == 42);
    CHECK(o.time_scale == 50);
    CHECK(o.modbus.transport == sim::Transport::kRtu);
    CHECK(o.modbus.unit_id == 3);
    CHECK(o.stand.speed_deg_s[1] == 15);
    CHECK(o.stand.accel_deg_s2[0] == 30);
    CHECK(o.block.Q(0, 1) == Approx(1.0));        // Rz(90°) frame rotation
    CHECK(o.block.gamma_offdiag(0, 1) == 0.001);  // mirrored
    CHECK(o.block.gamma_offdiag(1, 2) == -0.0005);
    CHECK(o.block.noise(1) == 0.002);
    CHECK(o.block.warmup.amplitude(2) == 0.01);
    CHECK(o.faults.garbage_bytes_s == 10);
    CHECK(o.faults.estop);
  }
  SECTION("unknown keys are rejected with file and key") {
    try {
      load("stand: {kapa: 1e-4}\n");
      FAIL("no error");
    } catch (const ConfigError& e) {
      CHECK(e.file() == "test.yaml");
      CHECK(e.key() == "stand.kapa");
      CHECK(std::string(e.what()).find("kappa") != std::string::npos);  // lists the allowed keys
    }
    CHECK_THROWS_AS(load("faults: {stall: 3}\n"), ConfigError);
    CHECK_THROWS_AS(load("bogus: 1\n"), ConfigError);
  }
  SECTION("bad values") {
    CHECK_THROWS_AS(load("modbus: {transport: udp}\n"), ConfigError);
    CHECK_THROWS_AS(load("block: {gamma_structure: lower, gamma_offdiag: {\"12\": 0.001}}\n"), ConfigError);
    CHECK_THROWS_AS(load("block: {gamma_structure: symmetric, gamma_offdiag: {\"12\": 0.001, \"21\": 0.002}}\n"),
                    ConfigError);
    CHECK_THROWS_AS(load("block: {Q: [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}\n"), ConfigError);
    CHECK_THROWS_AS(load("stand: {overshoot: 1.5}\n"), ConfigError);
    CHECK_THROWS_AS(load("time_scale: 0\n"), ConfigError);
  }
}
