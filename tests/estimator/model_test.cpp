// The measurement model (MODEL.md §2–3) and the paper's printed plans.
#include <yaml-cpp/yaml.h>
#include <catch2/catch.hpp>

#include <set>

#include "standcal/estimator/admissible.hpp"
#include "standcal/estimator/guaranteed_solver.hpp"
#include "standcal/estimator/model.hpp"

using namespace standcal::estimator;

TEST_CASE("h_2 is minus the derivative of m with respect to alpha") {
  for (double a : {0.3, 1.7, 4.0})
    for (double b : {0.1, 2.5, 5.9}) {
      const double h = 1e-6;
      const Eigen::Vector3d dm = (NominalForce(a + h, b) - NominalForce(a - h, b)) / (2 * h);
      REQUIRE((StandErrorMatrix(a, b).col(1) + dm).cwiseAbs().maxCoeff() < 1e-9);
    }
}

TEST_CASE("the regressor puts M_p at the plus or minus scale place by the sign of M_p") {
  const Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();
  // alpha = 0: accelerometer 3 reads +1 g; alpha = 180°: −1 g.
  const Vector18 up = Regressor(Q, 0.0, 0.0, 2);
  CHECK(up(13) == Approx(1.0));
  CHECK(up(14) == 0.0);
  const Vector18 down = Regressor(Q, M_PI, 0.0, 2);
  CHECK(down(13) == 0.0);
  CHECK(down(14) == Approx(-1.0));
  CHECK(up(17) == 1.0);  // bias w3
  CHECK(up(15) == 0.0);
}

TEST_CASE("a non-identity mounting rotates the regressor rows consistently") {
  const Eigen::Matrix3d Q = MountingFromAngles(0.2, -0.4, 1.1);
  REQUIRE(ValidateRotation(Q).empty());
  const double a = 0.7, b = 2.2;
  const auto F = Regressors(Q, a, b);
  const Eigen::Vector3d M = Q * NominalForce(a, b);
  const Eigen::Matrix3d QH = Q * StandErrorMatrix(a, b);
  for (int p = 0; p < 3; ++p) {
    CHECK((F.block<1, 3>(p, 0) - QH.row(p)).norm() < 1e-15);
    CHECK(F(p, OffDiagonalIndex(p, (p + 1) % 3)) == Approx(M((p + 1) % 3)));
  }
  CHECK(!ValidateRotation(2 * Q).empty());
}

TEST_CASE("both conventions have 18 independent named targets") {
  for (Convention c : {Convention::kA1, Convention::kA2}) {
    const auto targets = Targets(c);
    REQUIRE(targets.size() == 18);
    std::set<std::string> names;
    Matrix18 A;
    for (size_t k = 0; k < targets.size(); ++k) {
      names.insert(targets[k].name);
      A.row(k) = targets[k].a.transpose();
    }
    CHECK(names.size() == 18);
    CHECK(Eigen::FullPivLU<Matrix18>(A).rank() == 18);
  }
  // A2 splits misalignment and mounting angle symmetrically (MODEL.md §3).
  const auto a2 = Targets(Convention::kA2);
  CHECK(a2[9].a(5) == 0.5);
  CHECK(a2[12].a(5) == -0.5);
}

TEST_CASE("the paper's printed weights satisfy our unbiasedness equations to 1e-5") {
  const YAML::Node tables = YAML::LoadFile(std::string(STANDCAL_SOURCE_DIR) + "/config/paper-2022-tables.yaml");
  const auto targets = Targets(Convention::kA1);
  REQUIRE(tables["targets"].size() == 18);
  for (const auto& row : tables["targets"]) {
    const std::string name = row["name"].as<std::string>();
    auto it = std::find_if(targets.begin(), targets.end(), [&](const Target& t) { return t.name == name; });
    REQUIRE(it != targets.end());
    Vector18 a = Vector18::Zero();
    for (const auto& kv : row["a"]) a(kv.first.as<int>() - 1) = kv.second.as<double>();
    CHECK((a - it->a).norm() == 0.0);
    std::vector<WeightedPoint> weights;
    double sum_abs = 0;
    for (const auto& w : row["plan"]) {
      weights.push_back(
          {w["alpha"].as<double>(), w["beta"].as<double>(), w["group"].as<int>() - 1, w["weight"].as<double>()});
      sum_abs += std::abs(weights.back().weight);
    }
    INFO(name);
    CHECK(UnbiasednessResidual(Eigen::Matrix3d::Identity(), weights, a).cwiseAbs().maxCoeff() < 1e-5);
    CHECK(sum_abs == Approx(row["sum_abs_weights"].as<double>()).margin(2e-6));
  }
}

TEST_CASE("admissibility: larger bounds shrink every group's admissible set") {
  Grid grid;
  grid.alpha.step_deg = 1;
  grid.beta.step_deg = 10;
  SignBounds none;
  SignBounds some;
  some.v_max << 0.01, 0.01, 0.01;
  some.u12 = some.u13 = some.u23 = 0.02;
  const auto all = BuildAdmissibleSet(grid, Eigen::Matrix3d::Identity(), none);
  const auto fewer = BuildAdmissibleSet(grid, Eigen::Matrix3d::Identity(), some);
  for (int p = 0; p < 3; ++p) CHECK(fewer.per_group[p] < all.per_group[p]);
  for (const auto& c : fewer.candidates)
    REQUIRE(SignMargin(fewer.Q, some, fewer.AlphaDeg(c) * kDegToRad, fewer.BetaDeg(c) * kDegToRad, c.group) > 0);
  // M_3 = cos(alpha) = 0 at alpha = 90°: never admissible for group 3.
  for (const auto& c : all.candidates) REQUIRE(!(c.group == 2 && all.AlphaDeg(c) == 90.0));
}
