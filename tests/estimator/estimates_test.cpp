// Estimates from measurements: the guarantee holds for blocks across the
// envelope (data from an independent exact model), the consistency test, the
// a-posteriori intervals, the envelope refused, coarse calibration (§7),
// deletion residuals.
#include <catch2/catch.hpp>

#include <random>

#include "standcal/estimator/estimates.hpp"
#include "support/reference_model.hpp"

using namespace standcal::estimator;

namespace {

namespace ref = standcal::reference;

// A 10° grid with the demo's a-priori bounds (config/demo.yaml).
const Plan& TestPlan(Convention c = Convention::kA1) {
  static const Plan a1 = [] {
    PlanOptions o;
    o.grid.alpha.step_deg = o.grid.beta.step_deg = 10;
    o.bounds.v_max << 0.005, 0.005, 0.005;
    o.bounds.u12 = o.bounds.u13 = o.bounds.u23 = 0.005;
    o.sigma = 2e-5;
    return ComputePlan(o);
  }();
  static const Plan a2 = [] {
    PlanOptions o;
    o.grid.alpha.step_deg = o.grid.beta.step_deg = 10;
    o.bounds.v_max << 0.005, 0.005, 0.005;
    o.bounds.u12 = o.bounds.u13 = o.bounds.u23 = 0.005;
    o.convention = Convention::kA2;
    o.sigma = 2e-5;
    return ComputePlan(o);
  }();
  return c == Convention::kA1 ? a1 : a2;
}

// Averaged readings from the independent exact model (MODEL.md §8,
// tests/support/reference_model.hpp) at angles within `angle_error_deg` of the
// plan's, each reading within σ·ĝ of the truth (|ρ| ≤ σ, the run's assumption;
// half the rows at ±σ exactly, the worst case for the bounds).
std::vector<PositionMeasurement> Measure(const Plan& plan, const ref::Block& block, double sigma,
                                         double angle_error_deg, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::bernoulli_distribution extreme(0.5);
  std::vector<PositionMeasurement> out;
  for (size_t i = 0; i < plan.positions.size(); ++i) {
    PositionMeasurement m;
    m.plan_index = int(i);
    m.alpha_deg = plan.positions[i].alpha_deg + angle_error_deg * u(rng);
    m.beta_deg = plan.positions[i].beta_deg + angle_error_deg * u(rng);
    Eigen::Vector3d f = ref::Reading(block, m.alpha_deg * kDegToRad, m.beta_deg * kDegToRad);
    for (int p = 0; p < 3; ++p) {
      const double rho = extreme(rng) ? (u(rng) > 0 ? 1.0 : -1.0) : u(rng);
      f(p) += sigma * block.g_model * rho;
    }
    m.mean_reading = f;
    out.push_back(m);
  }
  return out;
}

EstimationOptions Options(const ref::Block& block, double sigma) {
  EstimationOptions o;
  o.sigma = sigma;
  o.g_model = block.g_model;
  return o;
}

// Every estimate and a-posteriori interval holds the truth; the data are
// consistent; nothing is contradicted.
void CheckGuarantee(const Plan& plan, const ref::Block& block, const EstimationResult& r) {
  REQUIRE(r.summary.ok);
  INFO(r.Problem());
  CHECK(r.Trustworthy());
  CHECK(r.fine.converged);
  CHECK(r.fine.remainder_max_sigma < 0.01);
  CHECK(r.consistency.checked);
  CHECK(r.consistency.consistent);
  // With the truth the exact residuals are ρ (|ρ| ≤ σ); on the linearised
  // model that is σ plus at most the remainder bound.
  CHECK(r.consistency.ratio <= 1.0 + r.consistency.remainder_max / 2e-5);
  CHECK(r.consistency.sigma_min_lower <= r.consistency.sigma_min);
  const Vector18 truth = ref::Targets(block);
  for (size_t k = 0; k < r.parameters.size(); ++k) {
    const auto& e = r.parameters[k];
    INFO(e.name << ": estimate " << e.estimate << ", truth " << truth(k) << ", bound " << *e.guaranteed_error);
    REQUIRE(e.name == plan.targets[k].target.name);
    CHECK(std::abs(e.estimate - truth(k)) <= *e.guaranteed_error);
    REQUIRE(e.a_posteriori);
    CHECK(std::abs(e.a_posteriori->estimate - truth(k)) <= e.a_posteriori->half_width);
    CHECK(e.a_posteriori->half_width <= *e.guaranteed_error * (1 + 1e-9));
    // The remainder is a small part of the bound once the fine stage has converged.
    CHECK(e.remainder_error < 0.01 * *e.guaranteed_error);
  }
}

}  // namespace

TEST_CASE("blocks across the envelope: every estimate and a-posteriori interval holds the truth", "[long]") {
  struct Case {
    const char* name;
    ref::Draw draw;
    double angle_error_deg;
  };
  auto draw = [](double angle, double scale, double misalignment, double bias, bool q) {
    ref::Draw d;
    d.angle = angle;
    d.scale = scale;
    d.misalignment = misalignment;
    d.bias = bias;
    d.random_q = q;
    return d;
  };
  const Case cases[] = {
      {"navigation grade, errors near the bounds", draw(4.8e-3, 4.5e-3, 4.5e-3, 0.01, false), 0.0},
      {"MEMS, 2 % scale errors", draw(3e-3, 0.02, 5e-3, 0.05, false), 0.0},
      {"MEMS, 5 % scale errors, reached angles off by 0.01°", draw(3e-3, 0.05, 5e-3, 0.05, false), 0.01},
      {"random mounting Q, 5 % scale errors", draw(3e-3, 0.05, 5e-3, 0.05, true), 0.002},
  };
  std::mt19937_64 rng(21);
  const double sigma = 2e-5;
  for (const Case& c : cases) {
    for (int trial = 0; trial < 3; ++trial) {
      INFO(c.name << ", trial " << trial);
      const ref::Block block = ref::RandomBlock(rng, c.draw);
      // A random mounting changes which positions are admissible: plan for it.
      Plan plan_q;
      const Plan* plan = &TestPlan();
      if (c.draw.random_q) {
        PlanOptions o = TestPlan().options;
        o.Q = block.Q;
        plan_q = ComputePlan(o);
        REQUIRE(plan_q.summary.ok);
        plan = &plan_q;
      }
      const auto m = Measure(*plan, block, sigma, c.angle_error_deg, rng);
      CheckGuarantee(*plan, block, EstimateFromMeasurements(*plan, m, Options(block, sigma)));
    }
  }
}

TEST_CASE("convention A2 with a symmetric block: the guarantee holds") {
  std::mt19937_64 rng(22);
  ref::Draw d;
  d.angle = 4e-3;
  d.scale = 0.03;
  d.misalignment = 4e-3;
  d.symmetric = true;
  const Plan& plan = TestPlan(Convention::kA2);
  for (int trial = 0; trial < 3; ++trial) {
    const ref::Block block = ref::RandomBlock(rng, d);
    const auto m = Measure(plan, block, 2e-5, 0.0, rng);
    CheckGuarantee(plan, block, EstimateFromMeasurements(plan, m, Options(block, 2e-5)));
  }
}

TEST_CASE("the linearisation about zero alone would be wrong here: the fine stage iterates") {
  // The size of what the iteration fixes: with 5 % scale errors and mounting
  // angles of 3e-3 the second-order products Γ·θ are ~1.5e-4, several bounds.
  std::mt19937_64 rng(23);
  ref::Draw d;
  d.angle = 3e-3;
  d.scale = 0.05;
  const ref::Block block = ref::RandomBlock(rng, d);
  const Plan& plan = TestPlan();
  const auto m = Measure(plan, block, 0.0, 0.0, rng);
  EstimationOptions one = Options(block, 2e-5);
  one.fine.max_iterations = 1;
  const auto r1 = EstimateFromMeasurements(plan, m, one);
  CHECK(!r1.summary.ok);  // not converged after one step
  CHECK(r1.summary.message.find("did not converge") != std::string::npos);
  const auto r = EstimateFromMeasurements(plan, m, Options(block, 2e-5));
  REQUIRE(r.summary.ok);
  CHECK(r.fine.iterations >= 2);
  CHECK(r.fine.iterations <= 6);
  // Noise-free data fit the exact model: sigma_min is rounding only.
  CHECK(r.consistency.sigma_min < 1e-9);
}

TEST_CASE("an offset at one position makes the data inconsistent, and the deletion residual points at it") {
  std::mt19937_64 rng(24);
  ref::Draw d;
  d.scale = 0.02;
  const ref::Block block = ref::RandomBlock(rng, d);
  const Plan& plan = TestPlan();
  auto m = Measure(plan, block, 0.5 * 2e-5, 0.0, rng);
  const size_t bad = 5;
  m[bad].mean_reading += Eigen::Vector3d(4, -4, 4) * 2e-5 * block.g_model;  // 4σ on every accelerometer
  const auto r = EstimateFromMeasurements(plan, m, Options(block, 2e-5));
  REQUIRE(r.summary.ok);
  CHECK(r.consistency.checked);
  CHECK(!r.consistency.consistent);
  CHECK(r.consistency.ratio > 1.0);
  CHECK(r.consistency.sigma_min_lower > 2e-5);  // certified from below, not just by the witness
  CHECK(!r.Trustworthy());
  CHECK(r.Problem().find("inconsistent with sigma") != std::string::npos);
  CHECK(!r.consistency.active_positions.empty());
  int argmax = -1;
  double best = -1;
  for (const auto& pr : r.residuals)
    if (std::isfinite(pr.deletion_residual_sigma) && pr.deletion_residual_sigma > best) {
      best = pr.deletion_residual_sigma;
      argmax = pr.plan_index;
    }
  CHECK(argmax == int(bad));
}

TEST_CASE("a stand error outside its a-priori bound is refused, not reported") {
  std::mt19937_64 rng(25);
  ref::Block block = ref::RandomBlock(rng, ref::Draw{});
  block.kappa = 0.02;  // bounds.v_max is 0.005: the plan's admissible signs assumed less
  const Plan& plan = TestPlan();
  const auto m = Measure(plan, block, 1e-5, 0.0, rng);
  const auto r = EstimateFromMeasurements(plan, m, Options(block, 2e-5));
  CHECK(!r.Trustworthy());
  bool named = false;
  for (const auto& v : r.violations)
    named |= v.find("kappa") != std::string::npos || v.find("sign") != std::string::npos;
  CHECK(named);
}

TEST_CASE("a coarse-stage scale error outside the envelope is refused with the reason") {
  std::mt19937_64 rng(26);
  ref::Block block = ref::RandomBlock(rng, ref::Draw{});
  block.gamma_plus(1) = block.gamma_minus(1) = 0.15;  // bounds.scale_max is 0.1
  const Plan& plan = TestPlan();
  const auto m = Measure(plan, block, 0.0, 0.0, rng);
  const auto r = EstimateFromMeasurements(plan, m, Options(block, 2e-5));
  CHECK(!r.Trustworthy());
  bool named = false;
  for (const auto& v : r.violations)
    named |= v.find("scale error") != std::string::npos && v.find("accelerometer 2") != std::string::npos;
  CHECK(named);
}

TEST_CASE("a gross outlier is named by the coarse fit") {
  std::mt19937_64 rng(27);
  const ref::Block block = ref::RandomBlock(rng, ref::Draw{});
  const Plan& plan = TestPlan();
  auto m = Measure(plan, block, 1e-5, 0.0, rng);
  m[7].mean_reading(2) = m[3].mean_reading(2) + 0.3 * block.g_model;  // a channel stuck at another value
  const auto r = EstimateFromMeasurements(plan, m, Options(block, 2e-5));
  CHECK(r.coarse.outlier == 7);
  CHECK(r.coarse_outlier_position == 7);
  CHECK(!r.Trustworthy());
}

TEST_CASE("without sigma: estimates, no bounds, no consistency verdict") {
  std::mt19937_64 rng(28);
  const ref::Block block = ref::RandomBlock(rng, ref::Draw{});
  const Plan& plan = TestPlan();
  const auto m = Measure(plan, block, 0.0, 0.0, rng);
  EstimationOptions o;
  o.g_model = block.g_model;
  const auto r = EstimateFromMeasurements(plan, m, o);
  REQUIRE(r.summary.ok);
  CHECK(!r.consistency.checked);
  CHECK(!r.Trustworthy());
  const Vector18 truth = ref::Targets(block);
  for (size_t k = 0; k < r.parameters.size(); ++k) {
    CHECK(!r.parameters[k].guaranteed_error);
    CHECK(std::abs(r.parameters[k].estimate - truth(k)) < 1e-10);
  }
}

TEST_CASE("least squares is never better than the optimal guaranteed estimator (same sigma)") {
  std::mt19937_64 rng(29);
  const ref::Block block = ref::RandomBlock(rng, ref::Draw{});
  const Plan& plan = TestPlan();
  const auto m = Measure(plan, block, 1e-5, 0.0, rng);
  const auto r = EstimateFromMeasurements(plan, m, Options(block, 2e-5));
  REQUIRE(r.summary.ok);
  for (const auto& e : r.parameters) {
    INFO(e.name);
    CHECK(e.least_squares_error_sigma >= e.guaranteed_error_sigma * (1 - 1e-6));
  }
}

TEST_CASE("a missing position is an error value naming it") {
  const Plan& plan = TestPlan();
  std::mt19937_64 rng(3);
  auto m = Measure(plan, ref::Block{}, 0.0, 0.0, rng);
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
  CHECK(c.outlier == -1);
  REQUIRE(c.residuals.size() == positions.size());
  for (double r : c.residuals) CHECK(std::abs(r) < 1e-7);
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
