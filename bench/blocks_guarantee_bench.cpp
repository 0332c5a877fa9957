// bench_guarantee_blocks [--runs N] [--seed S] [--grid STEP] [--sigma Σ]
//
// Monte Carlo validation of the guarantee with several blocks on one fixture,
// at the estimator's level (docs/estimator.md, "Several blocks"): N fixtures
// (default 240) of 2 to 4 blocks, each fixture one stand and blocks drawn
// inside config/demo.yaml's bounds (tests/support/reference_model.hpp's
// RandomFixture: stand errors and mounting angles up to 0.004 rad, scale
// errors up to 0.4 %, misalignments up to 0.004, biases up to 0.01 g, ĝ off
// by up to 6e-4) with mountings cycling through the identity, an axis
// permutation, a general rotation, 180° about x and 90° about z. Each block's
// averaged readings at its plan's positions come from the independent
// reference model plus an error within ±0.98 σ·ĝ (a random corner for half of
// the positions); each block is estimated on its own, and the stand's errors
// are combined from the trusted blocks (shared_stand.hpp). Prints: fixtures,
// blocks, trusted, silent wrong (a trusted estimate or interval missing the
// truth — must be 0), the combined stand errors and how many miss (must be
// 0), the median and worst |error| / bound, and the combined stand
// intervals as fractions of the narrowest block's. Not a test: a table for
// docs/estimator.md. The end-to-end version (the run loop measuring several
// blocks) is bench_guarantee once the run measures several blocks.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>

#include "standcal/config/section.hpp"
#include "standcal/estimator/plan.hpp"
#include "support/several_blocks_guarantee.hpp"

using namespace standcal;
namespace ref = standcal::reference;

int main(int argc, char** argv) {
  int runs = 240;
  uint64_t seed = 1;
  double grid = 10, sigma = 2e-5;
  for (int i = 1; i < argc; ++i) {
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_guarantee_blocks: %s needs a value\n", name);
        std::exit(2);
      }
      return argv[++i];
    };
    if (!std::strcmp(argv[i], "--runs"))
      runs = std::atoi(value("--runs"));
    else if (!std::strcmp(argv[i], "--seed"))
      seed = std::strtoull(value("--seed"), nullptr, 10);
    else if (!std::strcmp(argv[i], "--grid"))
      grid = std::atof(value("--grid"));
    else if (!std::strcmp(argv[i], "--sigma"))
      sigma = std::atof(value("--sigma"));
    else {
      std::fprintf(stderr, "usage: bench_guarantee_blocks [--runs N] [--seed S] [--grid STEP] [--sigma SIGMA]\n");
      return std::strcmp(argv[i], "--help") && std::strcmp(argv[i], "-h") ? 2 : 0;
    }
  }
  if (runs < 1 || !(grid > 0) || !(sigma > 0)) {
    std::fprintf(stderr, "bench_guarantee_blocks: --runs ≥ 1, --grid > 0, --sigma > 0\n");
    return 2;
  }
  const auto t0 = std::chrono::steady_clock::now();
  estimator::PlanOptions base;
  try {
    base = estimator::PlanOptions::FromYaml(
        config::Section::LoadFile(std::string(STANDCAL_SOURCE_DIR) + "/config/demo.yaml"),
        estimator::PlanOptions::kAdmissibilityScanMaxPoints, estimator::PlanDefaults::ForRun());
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "bench_guarantee_blocks: %s\n", e.what());
    return 2;
  }
  base.grid.alpha = {0, 360, grid};
  base.grid.beta = {0, 360, grid};
  base.sigma = sigma;
  const std::vector<estimator::Plan> plans = testing::FixturePlans(base);
  for (const auto& plan : plans)
    if (!plan.summary.ok) {
      std::fprintf(stderr, "bench_guarantee_blocks: no plan: %s\n", plan.summary.message.c_str());
      return 1;
    }
  std::mt19937_64 rng(seed);
  ref::Draw draw;
  int blocks = 0, trusted = 0, silent = 0, stand = 0, stand_wrong = 0, runs_by_size[5] = {0, 0, 0, 0, 0};
  std::vector<double> ratios, widths;
  std::vector<std::string> refusals, wrong;
  for (int run = 0; run < runs; ++run) {
    ++runs_by_size[2 + run % 3];
    const auto outcome = testing::RunNthFixture(run, plans, sigma, draw, rng);
    blocks += outcome.blocks;
    trusted += outcome.trustworthy;
    silent += outcome.silent_wrong;
    stand += outcome.stand_combined;
    stand_wrong += outcome.stand_wrong;
    widths.insert(widths.end(), outcome.stand_width_ratios.begin(), outcome.stand_width_ratios.end());
    ratios.insert(ratios.end(), outcome.ratios.begin(), outcome.ratios.end());
    refusals.insert(refusals.end(), outcome.refusals.begin(), outcome.refusals.end());
    wrong.insert(wrong.end(), outcome.wrong.begin(), outcome.wrong.end());
  }
  std::sort(ratios.begin(), ratios.end());
  std::sort(widths.begin(), widths.end());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "bench_guarantee_blocks: %d fixtures (%d of 2 blocks, %d of 3, %d of 4), grid %g deg, sigma %g, seed %llu\n",
      runs, runs_by_size[2], runs_by_size[3], runs_by_size[4], grid, sigma, (unsigned long long)seed);
  std::printf("blocks %d, trusted %d, refused %d, silent wrong %d\n", blocks, trusted, blocks - trusted, silent);
  std::printf("stand errors combined %d, missing the truth %d\n", stand, stand_wrong);
  if (!widths.empty())
    std::printf("combined stand interval / the narrowest block's: median %.3f, widest %.3f\n",
                widths[widths.size() / 2], widths.back());
  if (!ratios.empty())
    std::printf("|error| / guaranteed error over %zu estimates: median %.3f, worst %.3f\n", ratios.size(),
                ratios[ratios.size() / 2], ratios.back());
  for (size_t i = 0; i < refusals.size() && i < 5; ++i) std::printf("refused: %s\n", refusals[i].c_str());
  for (size_t i = 0; i < wrong.size() && i < 20; ++i) std::printf("WRONG: %s\n", wrong[i].c_str());
  std::printf("%.1f s\n", seconds);
  return silent == 0 && stand_wrong == 0 ? 0 : 1;
}
