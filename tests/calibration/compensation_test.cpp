// Applying a calibration: readings generated from MODEL.md §8's exact model
// (written out again in independent_exact_model.hpp with its own rotation
// formulas, sharing no code with the library) are compensated to the true
// specific force within the bound the guaranteed errors predict.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "calibration_test_util.hpp"
#include "independent_exact_model.hpp"
#include "standcal/calibration/compensation.hpp"

using namespace standcal::calibration;

namespace {

using independent_model::M3;
using independent_model::RotX;
using independent_model::RotY;
using independent_model::RotZ;
using independent_model::V3;

struct Truth {
  independent_model::Stand stand;
  M3 gamma_plus, gamma_minus;  // diagonal Γpp± and the same off-diagonal Γpj
  V3 bias;                     // Δf⁰, m/s²
  double g, g_model;           // g = stand.g
};

Truth RandomTruth(std::mt19937& rng, bool symmetric) {
  std::uniform_real_distribution<double> u(-1, 1);
  Truth t;
  t.stand.kappa = 3e-4 * u(rng);
  t.stand.alpha_star = 5e-4 * u(rng);
  t.stand.epsilon = 5e-4 * u(rng);
  t.stand.dalpha = 5e-4 * u(rng);
  t.stand.dbeta = 5e-4 * u(rng);
  t.stand.Q = RotZ(0.3 * u(rng)) * RotY(0.3 * u(rng)) * RotX(0.3 * u(rng));
  t.stand.vartheta = 1.5e-3 * V3(u(rng), u(rng), u(rng));
  M3 off = M3::Zero();
  off(1, 0) = 1.2e-3 * u(rng);
  off(2, 0) = 1.2e-3 * u(rng);
  off(2, 1) = 1.2e-3 * u(rng);
  if (symmetric) off = off + off.transpose().eval();
  t.gamma_plus = off;
  t.gamma_minus = off;
  for (int p = 0; p < 3; ++p) {
    t.gamma_plus(p, p) = 2e-3 * u(rng);
    t.gamma_minus(p, p) = t.gamma_plus(p, p) + 3e-4 * u(rng);
  }
  t.g_model = 9.81;
  t.g = 9.80665 * (1 + 2e-5 * u(rng));
  t.stand.g = t.g;
  t.bias = 1.5e-3 * t.g_model * V3(u(rng), u(rng), u(rng));
  return t;
}

// The block's readings for the true specific force f_z in its axes.
V3 Readings(const Truth& t, const V3& f_z) {
  M3 G = t.gamma_plus;
  for (int p = 0; p < 3; ++p)
    if (f_z(p) <= 0) G(p, p) = t.gamma_minus(p, p);
  return (M3::Identity() + G) * f_z + t.bias;
}

// The block's true parameters in the calibration's terms (docs/calibration.md
// §2): 1 + U = (g/ĝ)(1 + Γ), misalignments (g/ĝ)Γ, w = Δf⁰/ĝ; each estimate
// off by at most its guaranteed error (`corner`: exactly ± the error).
CalibrationInput Estimates(const Truth& t, const std::string& convention, std::mt19937& rng, bool corner) {
  CalibrationInput in = calibration_test::SampleInput(convention);
  in.metadata.g_model = t.g_model;
  const double k = t.g / t.g_model;
  std::uniform_real_distribution<double> u(-1, 1);
  for (ParameterValue& p : in.parameters) {
    const ParameterSpec& s = *FindParameterSpec(p.name);
    double truth = 0;
    switch (s.role) {
      case ParameterRole::kScaleFactor:
        truth = k * (1 + (s.positive_input ? t.gamma_plus : t.gamma_minus)(s.row, s.row)) - 1;
        p.guaranteed_error = 4e-5;
        break;
      case ParameterRole::kMisalignment:
        truth = k * t.gamma_plus(s.row, s.column);
        p.guaranteed_error = 4e-5;
        break;
      case ParameterRole::kBias:
        truth = t.bias(s.row) / t.g_model;
        p.guaranteed_error = 2e-5;
        break;
      default:
        continue;  // stand and mounting: not part of the compensation
    }
    const double e = u(rng);
    p.estimate = truth + p.guaranteed_error * (corner ? (e < 0 ? -1 : 1) : e);
  }
  return in;
}

}  // namespace

TEST_CASE(
    "compensated readings from the exact model at random attitudes are within the predicted bound of the true force") {
  std::mt19937 rng(20261216);
  std::uniform_real_distribution<double> angle(0, 2 * M_PI), tiny(-2e-5, 2e-5);
  for (const std::string convention : {"A1", "A2"}) {
    double worst_ratio = 0;
    int samples = 0, uncertain = 0;
    for (int block = 0; block < 12; ++block) {
      const Truth t = RandomTruth(rng, convention == "A2");
      const CalibrationResult built = BuildCalibration(Estimates(t, convention, rng, block % 2 == 0));
      INFO(built.error);
      REQUIRE(built.ok());
      const Calibration& c = *built.calibration;
      for (int i = 0; i < 400; ++i) {
        // Random attitudes, and some where an axis' input is nearly zero (the
        // stand's errors and ϑ decide its sign).
        double a = angle(rng), b = angle(rng);
        if (i % 10 == 0) {
          a = M_PI / 2 * (i / 10 % 4) + tiny(rng);
          b = M_PI / 2 * (i / 40 % 4) + tiny(rng);
        }
        const V3 f_true = independent_model::TrueForce(t.stand, a, b);
        const V3 expected = (t.g_model / t.g) * f_true;  // scaled so that gravity reads ĝ
        const CompensatedSample s = CompensateWithBound(c, Readings(t, f_true));
        uncertain += s.uncertain_sign_axes != 0;
        for (int p = 0; p < 3; ++p) {
          const double error = std::abs(s.force(p) - expected(p));
          INFO("convention " << convention << " block " << block << " sample " << i << " axis " << p + 1);
          REQUIRE(error <= s.bound(p) * (1 + 1e-9) + 1e-12);
          worst_ratio = std::max(worst_ratio, error / s.bound(p));
          // The bound is the first-order one, Σ_k E_pk |f_k| + e_b,p (|C| ≈ I;
          // E: 4e-5 on the diagonal and where Γ may be non-zero, A1 below the
          // diagonal, A2 everywhere), up to second-order terms: nothing larger.
          if (!s.uncertain_sign_axes) {
            double first_order = 2e-5 * t.g_model;
            for (int k = 0; k < 3; ++k)
              if (k <= p || convention == "A2") first_order += 4e-5 * std::abs(s.force(k));
            CHECK(s.bound(p) <= first_order * 1.01);
            CHECK(s.bound(p) >= first_order * 0.99);
          }
          ++samples;
        }
        CHECK(std::abs(s.force.norm() - t.g_model) <= s.bound.norm());
        // Compensate and the batch agree with the bounded one.
        CHECK(Compensate(c, Readings(t, f_true)) == s.force);
      }
    }
    INFO(convention << ": " << samples << " axis samples, worst error/bound " << worst_ratio);
    CHECK(samples == 12 * 400 * 3);
    // Estimates at the corners of their intervals reach most of the bound: it is not vacuous.
    CHECK(worst_ratio > 0.8);
    CHECK(uncertain > 0);  // the near-zero attitudes exercised the sign-uncertain case
  }
}

TEST_CASE("an error too large for a bound is reported as an infinite bound, not a small one") {
  CalibrationInput in = calibration_test::SampleInput();
  for (ParameterValue& p : in.parameters)
    if (p.name.rfind("U", 0) == 0) p.guaranteed_error = 1.5;  // |C|·E has a row sum > 1
  const CalibrationResult c = BuildCalibration(in);
  REQUIRE(c.ok());
  const CompensatedSample s = CompensateWithBound(*c.calibration, V3(0, 0, 9.81));
  CHECK(std::isinf(s.bound(0)));
}

TEST_CASE("the batch is the samples one by one, and counts are scaled by counts_scale first") {
  const CalibrationResult built = BuildCalibration(calibration_test::SampleInput());
  REQUIRE(built.ok());
  const Calibration& c = *built.calibration;
  Eigen::MatrixX3d readings(5, 3);
  readings << 0, 0, 9.81, 0, -9.81, 0, 5.5, -3.2, 7.1, -9.8, 0.01, -0.02, 0.001, 0.002, -0.003;
  const Eigen::MatrixX3d f = CompensateBatch(c, readings);
  for (int i = 0; i < 5; ++i) CHECK(f.row(i).transpose() == Compensate(c, readings.row(i).transpose()));
  // Signs picked per axis from r − b: a reading with axis 2 negative uses C["+-+"].
  const V3 r(1.0, -2.0, 9.0);
  CHECK(Compensate(c, r) == c.compensation[SignPatternFromKey("+-+").value()] * (r - c.bias));
  CHECK((ReadingFromCounts(c, V3(9810000, -5, 0)) - V3(9.81, -5e-6, 0)).norm() < 1e-14);
}
