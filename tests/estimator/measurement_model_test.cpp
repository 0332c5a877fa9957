// The exact measurement model in the targets' parameters (measurement_model.hpp):
// its linearisation at zero is MODEL.md §2, its Jacobian is the derivative,
// its remainder bound holds, and at the exact targets it reproduces an
// independent implementation of MODEL.md §8 (tests/support/reference_model.hpp).
#include <catch2/catch.hpp>

#include <random>

#include "standcal/estimator/measurement_model.hpp"
#include "support/reference_model.hpp"

using namespace standcal::estimator;
namespace ref = standcal::reference;

namespace {

Matrix18 TargetMatrix(Convention c) {
  Matrix18 A;
  const auto targets = Targets(c);
  for (int k = 0; k < kNumParameters; ++k) A.row(k) = targets[k].a.transpose();
  return A;
}

Eigen::Matrix3d RandomRotation(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Vector3d axis(u(rng), u(rng), u(rng));
  return Eigen::AngleAxisd(3.0 * u(rng), axis.normalized()).toRotationMatrix();
}

Vector18 RandomTargets(std::mt19937_64& rng, double size) {
  std::uniform_real_distribution<double> u(-1, 1);
  Vector18 t;
  for (int k = 0; k < kNumParameters; ++k) t(k) = size * u(rng);
  return t;
}

}  // namespace

TEST_CASE("exact model: linearised at zero it is MODEL.md §2 (J(0)·A = F) in both conventions") {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> angle(0, 2 * M_PI);
  for (Convention c : {Convention::kA1, Convention::kA2}) {
    const Matrix18 A = TargetMatrix(c);
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::Matrix3d Q = trial % 2 ? RandomRotation(rng) : Eigen::Matrix3d::Identity();
      const ExactMeasurementModel model(c, Q);
      const double a = angle(rng), b = angle(rng);
      const auto e = model.Evaluate(Vector18::Zero(), a, b);
      const auto F = Regressors(Q, a, b);
      INFO("convention " << ToString(c) << " trial " << trial);
      CHECK((e.jacobian * A - F).cwiseAbs().maxCoeff() < 1e-14);
      CHECK(e.z.cwiseAbs().maxCoeff() < 1e-15);  // no errors: z = 0
    }
  }
}

TEST_CASE("exact model: the Jacobian is the derivative (central differences)") {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> angle(0, 2 * M_PI);
  for (Convention c : {Convention::kA1, Convention::kA2}) {
    for (int trial = 0; trial < 10; ++trial) {
      const ExactMeasurementModel model(c, RandomRotation(rng));
      const Vector18 t = RandomTargets(rng, 0.03);
      const double a = angle(rng), b = angle(rng);
      const auto e = model.Evaluate(t, a, b);
      std::array<bool, 3> positive{e.input(0) > 0, e.input(1) > 0, e.input(2) > 0};
      for (int k = 0; k < kNumParameters; ++k) {
        const double h = 1e-6;
        Vector18 tp = t, tm = t;
        tp(k) += h;
        tm(k) -= h;
        const Eigen::Vector3d d =
            (model.Evaluate(tp, a, b, positive).z - model.Evaluate(tm, a, b, positive).z) / (2 * h);
        INFO(ToString(c) << " target " << k);
        CHECK((d - e.jacobian.col(k)).cwiseAbs().maxCoeff() < 1e-8);
      }
    }
  }
}

TEST_CASE("exact model: the remainder bound holds over the box, corners included") {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> angle(0, 2 * M_PI), u(-1, 1);
  std::bernoulli_distribution corner(0.5);
  double tightest = 0;  // largest actual / bound seen (the bound should not be loose by orders)
  for (Convention c : {Convention::kA1, Convention::kA2}) {
    for (int trial = 0; trial < 40; ++trial) {
      const ExactMeasurementModel model(c, trial % 3 ? RandomRotation(rng) : Eigen::Matrix3d::Identity());
      const Vector18 t0 = RandomTargets(rng, 0.05);
      Vector18 box;
      for (int k = 0; k < kNumParameters; ++k) box(k) = std::pow(10.0, -5 + 3 * (u(rng) + 1) / 2);  // 1e-5…1e-2
      const double a = angle(rng), b = angle(rng);
      const auto e0 = model.Evaluate(t0, a, b);
      const std::array<bool, 3> positive{e0.input(0) > 0, e0.input(1) > 0, e0.input(2) > 0};
      for (int s = 0; s < 50; ++s) {
        Vector18 d;
        for (int k = 0; k < kNumParameters; ++k) d(k) = box(k) * (corner(rng) ? (u(rng) > 0 ? 1 : -1) : u(rng));
        const auto e1 = model.Evaluate(t0 + d, a, b, positive);
        const Eigen::Vector3d actual = e1.z - e0.z - e0.jacobian * d;
        for (int p = 0; p < 3; ++p) {
          const double bound = model.RemainderBound(t0, box, p, positive[p]);
          INFO(ToString(c) << " trial " << trial << " group " << p);
          REQUIRE(std::abs(actual(p)) <= bound * (1 + 1e-9) + 1e-16);
          tightest = std::max(tightest, std::abs(actual(p)) / bound);
        }
      }
    }
  }
  CHECK(tightest > 0.05);  // within a factor 20 of the worst case seen
}

TEST_CASE("exact model: the sign-certainty radius bounds how far the input direction moves") {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> angle(0, 2 * M_PI), u(-1, 1);
  const ExactMeasurementModel model(Convention::kA1, RandomRotation(rng));
  for (int trial = 0; trial < 200; ++trial) {
    const Vector18 t0 = RandomTargets(rng, 0.01);
    Vector18 box;
    for (int k = 0; k < kNumParameters; ++k) box(k) = 1e-3 * (1 + u(rng));
    Vector18 d;
    for (int k = 0; k < kNumParameters; ++k) d(k) = box(k) * u(rng);
    const double a = angle(rng), b = angle(rng);
    const double moved = (model.InputDirection(t0 + d, a, b) - model.InputDirection(t0, a, b)).norm();
    REQUIRE(moved <= ExactMeasurementModel::InputDeviationBound(box) * (1 + 1e-12));
  }
}

TEST_CASE("exact model: at the exact targets it reproduces an independent MODEL.md §8 implementation") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> angle(0, 2 * M_PI);
  for (bool symmetric : {false, true}) {
    const Convention c = symmetric ? Convention::kA2 : Convention::kA1;
    for (int trial = 0; trial < 20; ++trial) {
      ref::Draw draw;
      draw.angle = 5e-3;
      draw.scale = trial % 2 ? 0.05 : 4e-3;
      draw.misalignment = 5e-3;
      draw.symmetric = symmetric;
      draw.random_q = trial % 3 == 0;
      draw.g_error = 1e-3;
      const ref::Block block = ref::RandomBlock(rng, draw);
      const Vector18 t = ref::Targets(block);
      const ExactMeasurementModel model(c, block.Q);
      for (int s = 0; s < 10; ++s) {
        const double a = angle(rng), b = angle(rng);
        const Eigen::Vector3d reading = ref::Reading(block, a, b);
        const Eigen::Vector3d z_ref = (reading - block.g_model * block.Q * NominalForce(a, b)) / block.g_model;
        const auto e = model.Evaluate(t, a, b);
        INFO(ToString(c) << " trial " << trial);
        CHECK((e.z - z_ref).cwiseAbs().maxCoeff() < 1e-14);
      }
    }
  }
}

TEST_CASE("rotation vectors: exp and log are inverse, small and large") {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(-1, 1);
  for (double size : {1e-9, 1e-5, 1e-2, 1.0, 3.0}) {
    const Eigen::Vector3d phi = size * Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const Eigen::Matrix3d R = RotationFromVector(phi);
    CHECK((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-15);
    CHECK((VectorFromRotation(R) - phi).norm() <= 1e-12 * std::max(1.0, size));
    const Eigen::Matrix3d independent = Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix();
    CHECK((R - independent).cwiseAbs().maxCoeff() < 1e-15);
  }
}
