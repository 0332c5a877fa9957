// The guarantee with several blocks on one fixture, at the estimator's level:
// random stands and blocks inside config/demo.yaml's bounds, readings from the
// independent reference model (support/several_blocks_guarantee.hpp).
#include <catch2/catch.hpp>

#include <map>
#include <random>

#include "standcal/config/section.hpp"
#include "standcal/estimator/plan.hpp"
#include "support/several_blocks_guarantee.hpp"

using namespace standcal;
namespace ref = standcal::reference;

TEST_CASE("several blocks: every trusted estimate of every block and the combined stand errors hold the truth",
          "[estimator][blocks]") {
  const auto root = config::Section::LoadFile(std::string(STANDCAL_SOURCE_DIR) + "/config/demo.yaml");
  estimator::PlanOptions base = estimator::PlanOptions::FromYaml(root);
  base.grid.alpha = {0, 360, 15};
  base.grid.beta = {0, 360, 15};
  const double sigma = 2e-5;
  base.sigma = sigma;
  const std::vector<estimator::Plan> plans = testing::FixturePlans(base);
  for (const auto& plan : plans) REQUIRE(plan.summary.ok);
  std::mt19937_64 rng(2024);
  ref::Draw draw;  // inside demo.yaml's bounds (v_max, u_max 0.005; scale 0.1; misalignment 0.05; bias 0.1)
  int blocks = 0, trusted = 0, silent = 0, stand_combined = 0, stand_wrong = 0;
  double width_ratio = 0;
  for (int run = 0; run < 6; ++run) {
    const auto outcome = testing::RunNthFixture(run, plans, sigma, draw, rng);
    for (const auto& line : outcome.wrong) UNSCOPED_INFO(line);
    for (const auto& line : outcome.refusals) UNSCOPED_INFO(line);
    blocks += outcome.blocks;
    trusted += outcome.trustworthy;
    silent += outcome.silent_wrong;
    stand_combined += outcome.stand_combined;
    stand_wrong += outcome.stand_wrong;
    for (double w : outcome.stand_width_ratios) width_ratio = std::max(width_ratio, w);
  }
  CHECK(blocks == 18);
  CHECK(silent == 0);
  CHECK(stand_wrong == 0);
  // Readings within σ of an in-bounds block: every block is trusted, so the
  // checks above are not vacuous.
  CHECK(trusted == blocks);
  CHECK(stand_combined == 18);
  CHECK(width_ratio <= 1.0);
}

TEST_CASE("several blocks: the reference fixture shares the stand and keeps every block inside the bounds",
          "[estimator][blocks]") {
  std::mt19937_64 rng(7);
  const ref::Draw draw;
  const auto mountings = testing::FixtureMountings();
  const auto fixture = ref::RandomFixture(rng, draw, {mountings[0], mountings[1], mountings[2]});
  REQUIRE(fixture.size() == 3);
  for (const auto& b : fixture) {
    CHECK(b.kappa == fixture[0].kappa);
    CHECK(b.dbeta == fixture[0].dbeta);
    CHECK(b.g_model == fixture[0].g_model);
    // θ (targets 13–15) within the draw's bound for every mounting: ϑ is re-based on the shared Δβ.
    const auto t = ref::Targets(b);
    for (int k = 12; k < 15; ++k) CHECK(std::abs(t(k)) <= draw.angle * (1 + 1e-3));
  }
  CHECK((fixture[1].Q - fixture[0].Q).norm() > 0.5);
  CHECK(fixture[1].gamma_plus != fixture[0].gamma_plus);
}
