// The shortest dwell of an accuracy-driven run (planning/accuracy_dwell.hpp,
// docs/estimator.md §Accuracy-driven runs): found against an independent scan
// over every whole-sample dwell with the estimator's own error prediction, the
// guarantee kept where σ(T) is not monotone, and the noise characterisation's
// stand time counted in every candidate's bench time.
#include <catch2/catch.hpp>

#include <cmath>

#include "standcal/config/section.hpp"
#include "standcal/estimator/plan.hpp"
#include "standcal/estimator/predicted_errors.hpp"
#include "standcal/planning/accuracy_choice.hpp"
#include "standcal/planning/accuracy_dwell.hpp"
#include "standcal/settings/daemon_config.hpp"

using namespace standcal;
using namespace standcal::planning;
using Catch::Contains;

namespace {

// The demo's per-target union (the fast solver: well under a second).
const estimator::Plan& DemoUnion() {
  static const estimator::Plan plan = [] {
    const auto root = config::Section::LoadFile(std::string(STANDCAL_SHIPPED_CONFIG_DIR) + "/demo.yaml");
    estimator::PlanOptions o = estimator::PlanOptions::FromYaml(
        root, estimator::PlanOptions::kAdmissibilityScanMaxPoints, estimator::PlanDefaults::ForRun());
    o.joint.joint = false;
    estimator::Plan p = estimator::ComputePlan(o);
    // Timed as a run orders it (run_plan_source.cpp).
    p.positions = estimator::OrderForMoveTime(p.positions, o.motion);
    p.run_time = estimator::ExpectedRunTime(p.positions, o.motion);
    return p;
  }();
  return plan;
}

constexpr double kRate = 100, kWhite = 1e-4, kCoverage = 4, kDrift = 2e-10, kFloor = 5e-8;

// White noise of kWhite per sample, a drift over the run, a resolution floor.
double WhiteSigma(double dwell_s, double horizon_s) {
  return kCoverage * kWhite / std::sqrt(dwell_s * kRate) + kDrift * horizon_s + kFloor;
}

double RunTimeAt(const estimator::Plan& plan, double dwell_s) {
  estimator::MotionOptions m = plan.options.motion;
  m.dwell_s = dwell_s;
  return estimator::WithPerPositionTimes(*plan.run_time, m).total_s;
}

// Every target's predicted guaranteed error at `dwell_s` with `sigma`, as requirements (× factor).
std::vector<AccuracyRequirement> ErrorsAt(const estimator::Plan& plan, double dwell_s, const SigmaOfDwell& sigma,
                                          double factor) {
  std::vector<AccuracyRequirement> r;
  for (const auto& e : estimator::PredictGuaranteedErrors(plan, sigma(dwell_s, RunTimeAt(plan, dwell_s))))
    r.push_back({e.name, e.total * factor});
  return r;
}

// The independent scan: every whole-sample dwell from `from_s` up, σ(T) and the
// estimator's prediction at it, until every requirement is met.
double ScannedShortestDwell(const estimator::Plan& plan, const std::vector<AccuracyRequirement>& required,
                            const SigmaOfDwell& sigma, double from_s, double to_s) {
  for (long m = std::lround(from_s * kRate); m <= std::lround(to_s * kRate); ++m) {
    const double t = double(m) / kRate;
    const auto errors = estimator::PredictGuaranteedErrors(plan, sigma(t, RunTimeAt(plan, t)));
    bool ok = true;
    for (const auto& r : required)
      for (const auto& e : errors)
        if (e.name == r.name && !(e.total <= r.required)) ok = false;
    if (ok) return t;
  }
  return NAN;
}

}  // namespace

TEST_CASE("the shortest dwell meeting every requirement is the one an independent whole-sample scan finds",
          "[daemon][accuracy]") {
  const estimator::Plan& plan = DemoUnion();
  REQUIRE(plan.summary.ok);
  REQUIRE(plan.run_time);
  // Requirements: every target's error at 13.37 s (off the ladder) for the
  // biases, looser (at 9 s) for the rest: the biases decide.
  std::vector<AccuracyRequirement> required = ErrorsAt(plan, 13.37, WhiteSigma, 1 + 1e-12);
  for (auto& r : required)
    if (r.name[0] != 'w') r.required *= std::sqrt(13.37 / 9.0);
  const DwellRange range{4, 30, kRate, {4, 6, 8, 10, 15, 20, 30}};
  const auto best = ShortestDwellCandidate(plan, 0, plan.options.motion, required, range, WhiteSigma, 120);
  REQUIRE(best);
  const double scanned = ScannedShortestDwell(plan, required, WhiteSigma, 4, 30);
  INFO("chosen " << best->dwell_s << " s, scanned " << scanned << " s");
  REQUIRE(std::isfinite(scanned));
  CHECK(std::abs(best->dwell_s - scanned) <= 0.01 * scanned);
  CHECK(best->dwell_s < 15);  // not the ladder's next dwell
  CHECK(best->shortest_dwell);
  CHECK(MeetsRequirements(*best, required));
  // The characterisation is in the bench time.
  CHECK(best->characterisation_s == 120);
  CHECK(best->bench_time_s == Approx(RunTimeAt(plan, best->dwell_s) + 120).epsilon(1e-12));
  // Among the ladder and it, the choice is it; its bench time is the optimum's to 1 %.
  std::vector<AccuracyCandidate> candidates;
  for (double d : range.also)
    candidates.push_back(MakeAccuracyCandidate(plan, 0, plan.options.motion, d, WhiteSigma, 120));
  candidates.push_back(*best);
  const AccuracyChoice choice = ChooseAccuracyRun(required, candidates, kCoverage, "white noise");
  REQUIRE(choice.ok);
  CHECK(choice.Chosen()->shortest_dwell);
  CHECK(choice.Chosen()->bench_time_s <= 1.01 * (RunTimeAt(plan, scanned) + 120));
  CHECK_THAT(choice.BriefReport(), Contains("the noise characterisation 120 s") && Contains("the shortest"));
  // The ladder's pick (15 s) is longer.
  CHECK(choice.candidates[4].feasible);
  CHECK(choice.candidates[4].bench_time_s > choice.Chosen()->bench_time_s);
}

TEST_CASE("the shortest dwell keeps the guarantee where σ(T) is not monotone, and is refused where none meets",
          "[daemon][accuracy]") {
  const estimator::Plan& plan = DemoUnion();
  REQUIRE(plan.run_time);
  // A measured σ_A wobbles: ±8 % in a period of 0.7 s.
  const SigmaOfDwell wobbly = [](double t, double h) { return WhiteSigma(t, h) * (1 + 0.08 * std::sin(9 * t)); };
  const std::vector<AccuracyRequirement> required = ErrorsAt(plan, 11.0, WhiteSigma, 1.0);
  const DwellRange range{4, 30, kRate, {}};
  const auto best = ShortestDwellCandidate(plan, 0, plan.options.motion, required, range, wobbly, 0);
  REQUIRE(best);
  CHECK(MeetsRequirements(*best, required));
  CHECK(best->sigma == Approx(wobbly(best->dwell_s, RunTimeAt(plan, best->dwell_s))).epsilon(1e-15));
  const double scanned = ScannedShortestDwell(plan, required, wobbly, 4, 30);
  INFO("chosen " << best->dwell_s << " s, scanned " << scanned << " s");
  CHECK(best->dwell_s >= scanned);
  CHECK(best->dwell_s <= 1.01 * scanned + 0.7);  // at most within the wobble's period (the scan's steps: 1 %)
  // Nothing in range meets: none.
  const std::vector<AccuracyRequirement> tight = ErrorsAt(plan, 60.0, WhiteSigma, 1.0);
  CHECK_FALSE(ShortestDwellCandidate(plan, 0, plan.options.motion, tight, range, WhiteSigma, 0));
  // A requirement met at the shortest dwell: the range's start.
  const std::vector<AccuracyRequirement> loose = ErrorsAt(plan, 2.0, WhiteSigma, 1.0);
  const auto first = ShortestDwellCandidate(plan, 0, plan.options.motion, loose, range, WhiteSigma, 0);
  REQUIRE(first);
  CHECK(first->dwell_s == 4);
}

TEST_CASE("the largest σ meeting every requirement: met there, missed 1e-6 above", "[daemon][accuracy]") {
  const estimator::Plan& plan = DemoUnion();
  const std::vector<AccuracyRequirement> required = ErrorsAt(plan, 10.0, WhiteSigma, 1.0);
  const double s = LargestFeasibleSigma(plan, required);
  const double expected = WhiteSigma(10.0, RunTimeAt(plan, 10.0));
  CHECK(s == Approx(expected).epsilon(1e-6));
  auto meets = [&](double sigma) {
    for (const auto& e : estimator::PredictGuaranteedErrors(plan, sigma))
      for (const auto& r : required)
        if (r.name == e.name && e.total > r.required) return false;
    return true;
  };
  CHECK(meets(s));
  CHECK_FALSE(meets(s * (1 + 1e-6)));
  CHECK(LargestFeasibleSigma(plan, {{"no_such_target", 1.0}}) == 0);
}

TEST_CASE("accuracy: the continuous dwell is on unless a ladder is given, within the block's limits",
          "[daemon][accuracy]") {
  auto parse = [](const std::string& accuracy) {
    return settings::ParseDaemonConfig(
        "grid: {alpha: [0, 360, 20], beta: [0, 360, 20]}\nrun: {g_model: 9.81}\nhardware: {backend: fake}\n"
        "accuracy: " +
            accuracy + "\n",
        "acc.yaml");
  };
  const settings::DaemonConfig c = parse("{biases: 1.0e-5}");
  REQUIRE(c.accuracy);
  CHECK(c.accuracy->ContinuousDwell());
  CHECK(c.accuracy->min_dwell_s == Approx(4));
  CHECK(c.accuracy->max_dwell_s == Approx(30));
  CHECK_FALSE(parse("{biases: 1.0e-5, dwell_s: [4, 10]}").accuracy->ContinuousDwell());
  CHECK(parse("{biases: 1.0e-5, dwell_s: [4, 10], continuous_dwell: true}").accuracy->ContinuousDwell());
  CHECK_FALSE(parse("{biases: 1.0e-5, continuous_dwell: false}").accuracy->ContinuousDwell());
}

TEST_CASE("the choice's record keeps the characterisation and the dwell search", "[daemon][accuracy]") {
  AccuracyCandidate c;
  c.dwell_s = 12.34;
  c.sigma = 1e-5;
  c.bench_time_s = 300;
  c.characterisation_s = 120;
  c.shortest_dwell = true;
  c.targets.push_back({"w1", 1.0, 0.0, 1e-5});
  const AccuracyChoice choice = ChooseAccuracyRun({{"w1", 2e-5}}, {c}, 4.0, "noise");
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  EmitAccuracyYaml(e, choice);
  const AccuracyChoice back = AccuracyChoiceFromYaml(YAML::Load(e.c_str()));
  REQUIRE(back.Chosen());
  CHECK(back.Chosen()->characterisation_s == 120);
  CHECK(back.Chosen()->shortest_dwell);
  CHECK(back.Chosen()->dwell_s == 12.34);
  CHECK_THAT(back.BriefReport(), Contains("300 s = the noise characterisation 120 s + the plan 180 s"));
}
