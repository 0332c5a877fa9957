// Estimates from measurements: guaranteed bounds hold, reached-angle
// recomputation (MODEL.md §6), least squares comparison, coarse calibration (§7).
#include <catch2/catch.hpp>

#include <random>

#include "standcal/estimator/estimates.hpp"

using namespace standcal::estimator;

namespace {

const Plan& TestPlan() {
  static const Plan plan = [] {
    PlanOptions o;
    o.grid.alpha.step_deg = o.grid.beta.step_deg = 10;
    o.bounds.v_max << 0.01356, 0, 0;
    o.bounds.u12 = 0.00408;
    o.bounds.u13 = o.bounds.u23 = 0.01764;
    o.sigma = 1e-6;
    return ComputePlan(o);
  }();
  return plan;
}

Vector18 RandomParameters(std::mt19937& rng, double stand, double scale, double other) {
  std::uniform_real_distribution<double> u(-1, 1);
  Vector18 x;
  for (int i = 0; i < 18; ++i) x(i) = u(rng) * (i < 3 ? stand : other);
  for (int p = 0; p < 3; ++p) {
    x(ScaleIndex(p, true)) = u(rng) * scale;
    x(ScaleIndex(p, false)) = u(rng) * scale;
  }
  return x;
}

// Readings that obey the linear model exactly at the reached angles, with
// |ρ| ≤ sigma: the guaranteed bounds must then hold without exception.
std::vector<PositionMeasurement> Measure(const Plan& plan, const Vector18& x, double g, double sigma,
                                         double angle_error_deg, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<PositionMeasurement> out;
  for (size_t i = 0; i < plan.positions.size(); ++i) {
    PositionMeasurement m;
    m.plan_index = int(i);
    m.alpha_deg = plan.positions[i].alpha_deg + angle_error_deg * u(rng);
    m.beta_deg = plan.positions[i].beta_deg + angle_error_deg * u(rng);
    const auto F = Regressors(plan.options.Q, m.alpha_deg * kDegToRad, m.beta_deg * kDegToRad);
    Eigen::Vector3d z = F * x;
    for (int p = 0; p < 3; ++p) z(p) += sigma * u(rng);
    m.mean_reading = g * (plan.options.Q * NominalForce(m.alpha_deg * kDegToRad, m.beta_deg * kDegToRad) + z);
    out.push_back(m);
  }
  return out;
}

}  // namespace

TEST_CASE("at the planned angles every estimate lies within its guaranteed bound of the truth") {
  const Plan& plan = TestPlan();
  REQUIRE(plan.summary.ok);
  std::mt19937 rng(7);
  EstimationOptions options;
  options.sigma = 1e-6;
  options.g_model = 9.81;
  for (int trial = 0; trial < 5; ++trial) {
    const Vector18 x = RandomParameters(rng, 1e-4, 5e-4, 5e-4);
    const auto m = Measure(plan, x, options.g_model, *options.sigma, 0.0, rng);
    const auto r = EstimateFromMeasurements(plan, m, options);
    REQUIRE(r.summary.ok);
    CHECK(!r.summary.coarse_applied);
    for (size_t k = 0; k < r.parameters.size(); ++k) {
      const auto& e = r.parameters[k];
      INFO(e.name);
      CHECK(e.recompute_method == "as-planned");
      CHECK(e.guaranteed_error_sigma == Approx(plan.targets[k].guaranteed_error).epsilon(1e-12));
      const double truth = plan.targets[k].target.a.dot(x);
      CHECK(std::abs(e.estimate - truth) <= *e.guaranteed_error * (1 + 1e-9));
      // Least squares uses every admissible measurement; its worst case for the
      // same σ is never better than the optimal guaranteed estimator's.
      CHECK(e.least_squares_error_sigma >= e.guaranteed_error_sigma * (1 - 1e-9));
      CHECK(std::abs(e.least_squares_estimate - truth) <= e.least_squares_error_sigma * 1e-6 * (1 + 1e-9));
    }
  }
}

TEST_CASE("angles not reached exactly: recomputed weights stay unbiased and close to optimal") {
  const Plan& plan = TestPlan();
  std::mt19937 rng(11);
  EstimationOptions options;
  options.sigma = 1e-6;
  options.coarse.enabled = false;  // the data are exactly linear; no coarse step wanted
  const Vector18 x = RandomParameters(rng, 1e-2, 1e-2, 1e-2);
  const auto m = Measure(plan, x, 1.0, *options.sigma, 0.1, rng);
  const auto r = EstimateFromMeasurements(plan, m, options);
  REQUIRE(r.summary.ok);
  int recomputed = 0;
  for (size_t k = 0; k < r.parameters.size(); ++k) {
    const auto& e = r.parameters[k];
    INFO(e.name << " via " << e.recompute_method);
    CHECK(e.recompute_method != "as-planned");
    recomputed++;
    const double truth = plan.targets[k].target.a.dot(x);
    CHECK(std::abs(e.estimate - truth) <= *e.guaranteed_error * (1 + 1e-9));
    CHECK(std::abs(e.guaranteed_error_sigma / e.planned_guaranteed_error_sigma - 1) < 0.05);
  }
  CHECK(recomputed == 18);
  CHECK(r.summary.max_error_change > 0);
  CHECK(r.summary.max_error_change < 0.05);

  // The planned weights applied blindly at the reached angles are biased by
  // Σ w (f̃ − f̄)·x̄, which for these parameters exceeds the noise bound for
  // some target: the recomputation is doing real work.
  double worst_blind_excess = 0;
  for (size_t k = 0; k < plan.targets.size(); ++k) {
    double blind = 0;
    for (const auto& w : plan.targets[k].weights)
      for (const auto& mm : m) {
        const auto& p = plan.positions[mm.plan_index];
        if (p.alpha_deg == w.alpha_deg && p.beta_deg == w.beta_deg)
          blind += w.weight * MeasurementZ(mm.mean_reading, 1.0, plan.options.Q, mm.alpha_deg, mm.beta_deg)(w.group);
      }
    const double truth = plan.targets[k].target.a.dot(x);
    worst_blind_excess = std::max(worst_blind_excess, std::abs(blind - truth) - plan.targets[k].guaranteed_error * 1e-6);
  }
  CHECK(worst_blind_excess > 0);
}

TEST_CASE("a missing position is an error value naming it") {
  const Plan& plan = TestPlan();
  std::mt19937 rng(3);
  auto m = Measure(plan, Vector18::Zero(), 1.0, 0.0, 0.0, rng);
  m.erase(m.begin() + 3);
  const auto r = EstimateFromMeasurements(plan, m, EstimationOptions{});
  CHECK(!r.summary.ok);
  CHECK(r.summary.message.find("was not measured") != std::string::npos);
}

TEST_CASE("coarse calibration recovers large scale factors and biases from the modulus") {
  const Plan& plan = TestPlan();
  const Eigen::Vector3d s(1.02, 0.985, 1.012), b(0.03, -0.02, 0.015);
  std::vector<PositionMeasurement> positions;
  for (size_t i = 0; i < plan.positions.size(); ++i) {
    PositionMeasurement m;
    m.plan_index = int(i);
    m.alpha_deg = plan.positions[i].alpha_deg;
    m.beta_deg = plan.positions[i].beta_deg;
    // The stand's angles may be off by a lot: the modulus does not care.
    const Eigen::Vector3d f = 9.81 * NominalForce((m.alpha_deg + 0.7) * kDegToRad, (m.beta_deg - 0.4) * kDegToRad);
    m.mean_reading = s.cwiseProduct(f) + b;
    positions.push_back(m);
  }
  const auto c = FitCoarseCalibration(positions, 9.81, CoarseOptions{});
  REQUIRE(c.fitted);
  CHECK(c.needed);
  CHECK((c.scale - s).cwiseAbs().maxCoeff() < 1e-7);
  CHECK((c.bias - b).cwiseAbs().maxCoeff() < 1e-6);
  CHECK(c.message.find("applied") != std::string::npos);
}

TEST_CASE("with large scale errors the coarse-corrected fine estimates keep their bounds") {
  const Plan& plan = TestPlan();
  std::mt19937 rng(5);
  EstimationOptions options;
  options.sigma = 1e-6;
  Vector18 x = RandomParameters(rng, 1e-6, 0, 5e-4);
  // Scale errors of 1–2 %, asymmetric; biases of 1 %.
  x(ScaleIndex(0, true)) = 0.020;
  x(ScaleIndex(0, false)) = 0.019;
  x(ScaleIndex(1, true)) = -0.015;
  x(ScaleIndex(1, false)) = -0.0152;
  x(ScaleIndex(2, true)) = 0.012;
  x(ScaleIndex(2, false)) = 0.0121;
  x(15) = 0.01;
  const auto m = Measure(plan, x, 1.0, *options.sigma, 0.0, rng);
  const auto r = EstimateFromMeasurements(plan, m, options);
  REQUIRE(r.summary.ok);
  CHECK(r.summary.coarse_applied);
  for (size_t k = 0; k < r.parameters.size(); ++k) {
    const auto& e = r.parameters[k];
    INFO(e.name);
    const double truth = plan.targets[k].target.a.dot(x);
    // First-order composition: the residual (s − 1)·v term is ~2e-8 here.
    CHECK(std::abs(e.estimate - truth) <= *e.guaranteed_error * (1 + 1e-6) + 1e-7);
  }
}

TEST_CASE("DeletionResiduals: equal to refitting without the position, and point at a biased one") {
  const Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 2e-6);
  Vector18 x_true;
  for (int j = 0; j < kNumParameters; ++j) x_true(j) = 1e-3 * std::sin(1.0 + j);
  std::vector<Eigen::Matrix<double, 3, kNumParameters>> F;
  std::vector<Eigen::Vector3d> z;
  for (int a = 0; a < 360; a += 45)
    for (int b = 0; b < 360; b += 60) {
      F.push_back(Regressors(Q, a * kDegToRad, b * kDegToRad));
      z.push_back(F.back() * x_true + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
  const size_t biased = 17;
  z[biased] += Eigen::Vector3d(5e-4, 5e-4, 5e-4);
  const std::vector<double> d = DeletionResiduals(F, z);
  REQUIRE(d.size() == F.size());
  // The closed form against an explicit refit of the others, for a few positions.
  for (size_t k : {size_t(0), biased, F.size() - 1}) {
    Matrix18 normal = Matrix18::Zero();
    Vector18 rhs = Vector18::Zero();
    for (size_t i = 0; i < F.size(); ++i) {
      if (i == k) continue;
      normal += F[i].transpose() * F[i];
      rhs += F[i].transpose() * z[i];
    }
    const Vector18 x_without = normal.fullPivLu().solve(rhs);
    const double direct = (z[k] - F[k] * x_without).cwiseAbs().maxCoeff();
    CHECK(d[k] == Approx(direct).epsilon(1e-6));
  }
  const size_t argmax = size_t(std::max_element(d.begin(), d.end()) - d.begin());
  CHECK(argmax == biased);
  CHECK(d[biased] > 4e-4);
  // Too few positions to determine x: no verdict.
  const std::vector<Eigen::Matrix<double, 3, kNumParameters>> few(F.begin(), F.begin() + 3);
  const std::vector<Eigen::Vector3d> few_z(z.begin(), z.begin() + 3);
  for (double v : DeletionResiduals(few, few_z)) CHECK(std::isnan(v));
}
