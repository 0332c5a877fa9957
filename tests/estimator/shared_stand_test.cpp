// The stand's errors from several blocks: the intersection of their
// guaranteed intervals (shared_stand.hpp).
#include <catch2/catch.hpp>

#include <algorithm>
#include <random>

#include "standcal/estimator/shared_stand.hpp"

using namespace standcal::estimator;
using Catch::Contains;

TEST_CASE("several blocks: the stand's interval is the intersection, holds the truth, no wider than the narrowest",
          "[estimator][blocks]") {
  std::mt19937_64 rng(24);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), width(1e-7, 1e-3);
  int draws = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const double truth = 5e-3 * unit(rng);
    const int n = 1 + int(rng() % 8);
    std::vector<BlockInterval> v;
    double narrowest = 1;
    for (int b = 0; b < n; ++b) {
      const double e = width(rng);
      v.push_back({"B" + std::to_string(b), truth + e * unit(rng), e});  // each holds the truth
      narrowest = std::min(narrowest, e);
    }
    const SharedStandError s = IntersectIntervals("kappa", "rad", v);
    REQUIRE(s.consistent);
    CHECK(s.problem.empty());
    // Rounding of the end points: a few ulps of the largest magnitude.
    REQUIRE(std::abs(s.estimate - truth) <= s.error + 1e-15);
    REQUIRE(s.error <= narrowest * (1 + 1e-12) + 1e-18);
    CHECK(s.narrowest_error == narrowest);
    ++draws;
  }
  CHECK(draws == 20000);
}

TEST_CASE("several blocks: disjoint intervals are a contradiction naming both blocks, not an estimate",
          "[estimator][blocks]") {
  const SharedStandError s =
      IntersectIntervals("epsilon", "rad", {{"SN-1", 1e-3, 1e-4}, {"SN-2", 1.05e-3, 1e-4}, {"SN-3", 1.5e-3, 1e-4}});
  CHECK_FALSE(s.consistent);
  CHECK_THAT(s.problem, Contains("SN-1") && Contains("SN-3") && Contains("no common point"));
  CHECK_FALSE(IntersectIntervals("kappa", "rad", {}).consistent);
  CHECK_FALSE(IntersectIntervals("kappa", "rad", {{"SN-1", 0, -1}}).consistent);
  CHECK_FALSE(IntersectIntervals("kappa", "rad", {{"SN-1", std::nan(""), 1}}).consistent);
  // Touching end points are a common point.
  CHECK(IntersectIntervals("kappa", "rad", {{"A", 0, 1}, {"B", 2, 1}}).consistent);
}

TEST_CASE("several blocks: CombineStandErrors takes each block's κ, Δα − α*, ε and skips unbounded ones",
          "[estimator][blocks]") {
  auto result = [](double k, double ek, double d, double e) {
    EstimationResult r;
    for (const auto& t : Targets(Convention::kA1)) {
      ParameterEstimate p;
      p.name = t.name;
      p.unit = t.unit;
      r.parameters.push_back(p);
    }
    r.parameters[0].estimate = k;
    r.parameters[0].guaranteed_error = ek;
    r.parameters[1].estimate = d;
    r.parameters[1].guaranteed_error = e;
    r.parameters[2].estimate = 0;  // epsilon: no bound
    return r;
  };
  const auto s = CombineStandErrors({"A", "B"}, {result(1e-3, 2e-4, 0, 1e-4), result(1.1e-3, 1e-4, 5e-5, 1e-4)});
  REQUIRE(s.size() == 3);
  CHECK(s[0].name == "kappa");
  CHECK(s[0].consistent);
  // [0.8e-3, 1.2e-3] ∩ [1.0e-3, 1.2e-3] = [1.0e-3, 1.2e-3].
  CHECK(s[0].estimate == Approx(1.1e-3).epsilon(1e-12));
  CHECK(s[0].error == Approx(1e-4).epsilon(1e-9));
  CHECK(s[0].narrowest == "B");
  CHECK(s[1].blocks.size() == 2);
  CHECK(s[2].name == "epsilon");
  CHECK_FALSE(s[2].consistent);
  CHECK_THAT(s[2].problem, Contains("no block bounds it"));
}
