// Accuracy-driven runs, the pure parts: the overlapping Allan deviation, the
// σ a dwell guarantees, the choice of (tolerance, dwell), and `accuracy:`
// (docs/estimator.md §Accuracy-driven runs, docs/daemon.md §1).
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "standcal/checks/allan_deviation.hpp"
#include "standcal/checks/noise_characterisation.hpp"
#include "standcal/config/section.hpp"
#include "standcal/planning/accuracy_choice.hpp"
#include "standcal/settings/daemon_config.hpp"

using namespace standcal;
using namespace standcal::settings;
using namespace standcal::checks;
using namespace standcal::planning;
using Catch::Contains;

TEST_CASE("Allan deviation of a hand-computed series", "[daemon][accuracy]") {
  // y = 1, 3, 2, 6 at 1 Hz. τ = 1: differences 2, −1, 4: σ² = (4 + 1 + 16) / (2·1·3) = 3.5.
  // τ = 2: one pair, sums of differences (2 − 1) + (6 − 3) = 4: σ² = 16 / (2·4·1) = 2.
  // τ = 3: fewer than two averages fit; τ = 0.2 rounds to m = 0.
  const std::vector<double> a = AllanDeviation({1, 3, 2, 6}, 1.0, {1, 2, 3, 0.2});
  REQUIRE(a.size() == 4);
  CHECK(a[0] == Approx(std::sqrt(3.5)).epsilon(1e-12));
  CHECK(a[1] == Approx(std::sqrt(2.0)).epsilon(1e-12));
  CHECK(std::isnan(a[2]));
  CHECK(std::isnan(a[3]));
  CHECK(std::isnan(AllanDeviation({1, 2, 3}, 0.0, {1})[0]));
}

TEST_CASE("Allan deviation of a linear drift is d·τ/√2, whatever the offset", "[daemon][accuracy]") {
  const double rate = 50, d = 3e-4;  // per second
  std::vector<double> y;
  for (int i = 0; i < 5000; ++i) y.push_back(9.81 + d * i / rate);
  const std::vector<double> taus{0.02, 1, 10, 50};
  const std::vector<double> a = AllanDeviation(y, rate, taus);
  for (size_t i = 0; i < taus.size(); ++i) CHECK(a[i] == Approx(d * taus[i] / std::sqrt(2.0)).epsilon(1e-6));
}

TEST_CASE("Allan deviation of white noise is σ/√(τ·rate) within its statistical tolerance", "[daemon][accuracy]") {
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> normal(0.0, 2e-3);
  const double rate = 100;
  std::vector<double> y(200000);
  for (double& v : y) v = normal(rng);
  const std::vector<double> taus{0.01, 0.1, 1, 10};
  const std::vector<double> a = AllanDeviation(y, rate, taus);
  // Relative standard error of an overlapping ADEV with N/m averages is about
  // 1/√(N/m) for white noise (SP 1065 §5.3): 0.2 %, 0.7 %, 2 %, 7 %; allow 3×.
  const std::vector<double> tolerance{0.01, 0.02, 0.06, 0.21};
  for (size_t i = 0; i < taus.size(); ++i) {
    const double expected = 2e-3 / std::sqrt(taus[i] * rate);
    INFO("tau " << taus[i] << ": " << a[i] << " against " << expected);
    CHECK(std::abs(a[i] / expected - 1) < tolerance[i]);
  }
}

TEST_CASE("the σ a dwell guarantees: k·max σ_A + max drift × horizon + floor", "[daemon][accuracy]") {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1e-4);
  const double rate = 100;
  std::array<std::vector<double>, 3> s;
  for (int i = 0; i < 12000; ++i) {
    s[0].push_back(normal(rng));
    s[1].push_back(3 * normal(rng));                // the noisiest axis decides
    s[2].push_back(1e-6 * i / rate + normal(rng));  // drift 1e-6 per s
  }
  const NoiseCharacterisation n = CharacteriseNoise(s, rate, {4, 10}, 5e-8);
  CHECK(n.samples == 12000);
  CHECK(n.duration_s == Approx(120));
  CHECK(n.drift_per_s[2] == Approx(1e-6).margin(3 * n.drift_se_per_s[2]));
  CHECK(n.MaxDrift() == Approx(std::abs(n.drift_per_s[2])).margin(2e-7));
  CHECK(n.MaxAllan(0) == Approx(3e-4 / std::sqrt(400)).epsilon(0.15));
  CHECK(GuaranteedSigma(n, 0, 4.0, 300) == Approx(4 * n.MaxAllan(0) + n.MaxDrift() * 300 + 5e-8).epsilon(1e-12));
  CHECK(GuaranteedSigma(n, 1, 4.0, 300) < GuaranteedSigma(n, 0, 4.0, 300));
  CHECK_THAT(n.BriefReport(), Contains("σ_A(4 s)"));
}

namespace {
// One target w1 with Σ|w| = c, no remainder; bench time = positions × (dwell + 2).
AccuracyCandidate Candidate(double tol, double dwell, double sigma, double c, int positions) {
  AccuracyCandidate k;
  k.tolerance = tol;
  k.dwell_s = dwell;
  k.sigma = sigma;
  k.positions = positions;
  k.bench_time_s = positions * (dwell + 2);
  k.targets.push_back({"w1", c, 0.0, sigma * c});
  k.targets.push_back({"kappa", 1.0, 1e-9, sigma + 1e-9});
  return k;
}
std::vector<AccuracyCandidate> TwoByTwo() {
  // tolerance 0: 10 positions, c = 1; tolerance 0.1: 5 positions, c = 1.1;
  // dwell 4 s: σ = 2e-5, dwell 10 s: σ = 1e-5.
  return {Candidate(0, 4, 2e-5, 1.0, 10), Candidate(0, 10, 1e-5, 1.0, 10), Candidate(0.1, 4, 2e-5, 1.1, 5),
          Candidate(0.1, 10, 1e-5, 1.1, 5)};
}
}  // namespace

TEST_CASE("the choice: the feasible candidate with the least bench time, the others with why", "[daemon][accuracy]") {
  // w1 ≤ 1.5e-5: the 4 s dwells miss (2e-5, 2.2e-5); both 10 s dwells meet it
  // (1e-5: 120 s; 1.1e-5: 60 s) — the tolerance 0.1 plan is chosen.
  const AccuracyChoice c = ChooseAccuracyRun({{"w1", 1.5e-5}}, TwoByTwo(), 4.0, "noise");
  REQUIRE(c.ok);
  REQUIRE(c.chosen == 3);
  CHECK(c.Chosen()->bench_time_s == 60);
  CHECK(c.candidates[3].verdict == "chosen");
  CHECK_THAT(c.candidates[0].verdict, Contains("misses w1: 2e-05 > 1.5e-05 (+33.3 %)"));
  CHECK_THAT(c.candidates[2].verdict, Contains("misses w1: 2.2e-05 > 1.5e-05 (+46.7 %)"));
  CHECK(c.candidates[1].feasible);
  CHECK_THAT(c.candidates[1].verdict, Contains("60 s longer"));
  CHECK_THAT(c.BriefReport(), Contains("dwell 10 s, joint-plan tolerance 0.1"));
  CHECK(c.TableLines().size() == 5);
  // A looser requirement lets the shortest run through: tolerance 0.1, 4 s (30 s).
  CHECK(ChooseAccuracyRun({{"w1", 2.5e-5}}, TwoByTwo(), 4.0, "").chosen == 2);
  // A requirement on another target joins in: kappa ≤ 1.5e-5 needs σ ≤ 1.5e-5 − 1e-9.
  CHECK(ChooseAccuracyRun({{"w1", 2.5e-5}, {"kappa", 1.5e-5}}, TwoByTwo(), 4.0, "").chosen == 3);
}

TEST_CASE("the choice: an unreachable requirement names the parameter and the best reachable value",
          "[daemon][accuracy]") {
  const AccuracyChoice c = ChooseAccuracyRun({{"kappa", 1e-3}, {"w1", 5e-6}}, TwoByTwo(), 4.0, "");
  CHECK_FALSE(c.ok);
  CHECK(c.Chosen() == nullptr);
  CHECK_THAT(c.message, Contains("w1 requires 5e-06, the best reachable is 1e-05 (dwell 10 s, tolerance 0, σ 1e-05)"));
  CHECK_THAT(c.message, !Contains("kappa"));
  for (const auto& k : c.candidates) CHECK_FALSE(k.feasible);
}

TEST_CASE("the choice survives its YAML record", "[daemon][accuracy]") {
  const AccuracyChoice c = ChooseAccuracyRun({{"w1", 1.5e-5}}, TwoByTwo(), 4.0, "noise line");
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  EmitAccuracyYaml(e, c);
  const AccuracyChoice back = AccuracyChoiceFromYaml(YAML::Load(e.c_str()));
  REQUIRE(back.ok);
  CHECK(back.chosen == 3);
  CHECK(back.noise == "noise line");
  CHECK(back.Chosen()->sigma == c.Chosen()->sigma);
  CHECK(back.candidates[0].verdict == c.candidates[0].verdict);
  CHECK(back.candidates[1].targets[0].total == c.candidates[1].targets[0].total);
  CHECK(back.requirements[0].required == 1.5e-5);
}

namespace {
const char* kRun =
    "grid: {alpha: [0, 360, 20], beta: [0, 360, 20]}\n"
    "run: {g_model: 9.81}\n"
    "hardware: {backend: fake}\n";
DaemonConfig Parse(const std::string& extra) { return ParseDaemonConfig(std::string(kRun) + extra, "acc.yaml"); }
std::string ErrorOf(const std::string& extra) {
  try {
    Parse(extra);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("accuracy: groups and parameters, σ derived, candidate dwells within the block's limits",
          "[daemon][accuracy][config]") {
  const DaemonConfig c = Parse("accuracy: {scale_factors: 2.0e-5, U11_plus: 1.0e-5, biases: 3.0e-5}\n");
  REQUIRE(c.accuracy);
  CHECK_FALSE(c.plan.sigma);
  CHECK(c.accuracy->RequiredFor("U11_plus") == 1e-5);  // the parameter wins over its group
  CHECK(c.accuracy->RequiredFor("U22_minus") == 2e-5);
  CHECK(c.accuracy->RequiredFor("w3") == 3e-5);
  CHECK_FALSE(c.accuracy->RequiredFor("kappa"));
  CHECK(c.accuracy->coverage == 4);
  CHECK(c.accuracy->tolerances == std::vector<double>{0, 0.05, 0.1});
  // checks.min_samples 200 kept after at most half the dwell cut at 100 Hz:
  // ≥ 4 s; characterisation 120 s / 4: ≤ 30 s.
  CHECK(c.accuracy->dwell_s == std::vector<double>{4, 6, 8, 10, 15, 20, 30});
  CHECK(AccuracyGroupOf("theta2") == "stand_angles");
  CHECK(AccuracyGroupOf("Gamma31") == "misalignments");
}

TEST_CASE("accuracy: configuration errors name the key and what is allowed", "[daemon][accuracy][config]") {
  CHECK_THAT(ErrorOf("accuracy: {biases: 1.0e-5, bias: 1}\n"),
             Contains("accuracy.bias") && Contains("allowed") && Contains("scale_factors") && Contains("U11_plus"));
  CHECK_THAT(ErrorOf("sigma: 2.0e-5\naccuracy: {biases: 1.0e-5}\n"), Contains("sigma") && Contains("remove one"));
  CHECK_THAT(ErrorOf("accuracy: {coverage: 4}\n"), Contains("at least one required guaranteed error"));
  CHECK_THAT(ErrorOf("accuracy: {biases: -1}\n"), Contains("accuracy.biases"));
  CHECK_THAT(ErrorOf("accuracy: {biases: 1.0e-5, coverage: 2}\n"),
             Contains("accuracy.coverage") && Contains("sigma_coverage"));
  CHECK_THAT(ErrorOf("accuracy: {biases: 1.0e-5, dwell_s: [2, 10]}\n"),
             Contains("accuracy.dwell_s") && Contains("[4, 30]"));
  CHECK_THAT(ErrorOf("accuracy: {biases: 1.0e-5, tolerances: [0, 2]}\n"), Contains("accuracy.tolerances"));
  CHECK_THAT(ErrorOf("accuracy: {biases: 1.0e-5, characterisation_s: 10}\n"), Contains("accuracy.characterisation_s"));
  CHECK_THAT(ErrorOf(""), Contains("sigma") && Contains("accuracy:"));  // sigma missing: accuracy: is the other way
  CHECK_THAT(ErrorOf("accuracy: [1, 2]\n"), Contains("accuracy"));
}
