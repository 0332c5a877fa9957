// bench_multi_block [CONFIG] [--step DEG] [--tolerance T] [--other generic|rz90] [--search quick|thorough]
//                   [--max-blocks N]
//
// Several blocks in one run (multi_block_plan.hpp) on a configuration's grid
// and bounds (default config/demo.yaml, the run's plan defaults: joint, quick
// search, the file's tolerance and sigma). For N = 1..4 blocks — identity, an
// axis permutation, another mounting (generic: MountingFromAngles(30°, 20°,
// 45°); rz90: 90° about z), 180° about x — it prints the shared run's
// predicted time and positions next to the N single-block runs (each block's
// own joint plan, computed in the same run), the ratios, each stand target's
// best bound over the blocks next to the identity block's single-block
// bound, and the planning wall time.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "standcal/config/section.hpp"
#include "standcal/estimator/multi_block_plan.hpp"
#include "standcal/estimator/plan.hpp"

using namespace standcal::estimator;

int main(int argc, char** argv) {
  std::string config = std::string(STANDCAL_SOURCE_DIR) + "/config/demo.yaml";
  double step = 0, tolerance = -1;
  std::string other = "generic", search;
  int max_blocks = 4;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--step") && i + 1 < argc)
      step = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--tolerance") && i + 1 < argc)
      tolerance = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--other") && i + 1 < argc)
      other = argv[++i];
    else if (!std::strcmp(argv[i], "--search") && i + 1 < argc)
      search = argv[++i];
    else if (!std::strcmp(argv[i], "--max-blocks") && i + 1 < argc)
      max_blocks = std::atoi(argv[++i]);
    else
      config = argv[i];
  }
  PlanOptions base = PlanOptions::FromYaml(standcal::config::Section::LoadFile(config),
                                           PlanOptions::kAdmissibilityScanMaxPoints, PlanDefaults::ForRun());
  if (step > 0) base.grid.alpha.step_deg = base.grid.beta.step_deg = step;
  if (tolerance >= 0) base.joint.tolerance = tolerance;
  if (!search.empty()) {
    const double tol = base.joint.tolerance;
    base.joint = JointOptions::ForSearch(search == "thorough" ? JointSearch::kThorough : JointSearch::kQuick);
    base.joint.joint = true;
    base.joint.tolerance = tol;
  }
  Eigen::Matrix3d permutation, third, rx180 = Eigen::Vector3d(1, -1, -1).asDiagonal();
  permutation << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  if (other == "rz90")
    third << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  else
    third = MountingFromAngles(30 * kDegToRad, 20 * kDegToRad, 45 * kDegToRad);
  const std::vector<std::pair<const char*, Eigen::Matrix3d>> mountings = {
      {"identity", Eigen::Matrix3d::Identity()},
      {"permutation [[0,1,0],[0,0,1],[1,0,0]]", permutation},
      {other == "rz90" ? "90 deg about z" : "MountingFromAngles(30, 20, 45 deg)", third},
      {"180 deg about x", rx180}};
  const double sigma = base.sigma.value_or(1.0);
  std::printf(
      "bench_multi_block: %s, grid step %g/%g deg, convention %s, tolerance %g, search %s, sigma %g, "
      "settle %g s, dwell %g s per position\n",
      config.c_str(), base.grid.alpha.step_deg, base.grid.beta.step_deg, ToString(base.convention),
      base.joint.tolerance, ToString(base.joint.search), sigma, base.motion.settle_s, base.motion.dwell_s);
  for (size_t b = 0; b < mountings.size() && int(b) < max_blocks; ++b)
    std::printf("  block %zu: %s\n", b + 1, mountings[b].first);
  const std::vector<Target> targets = Targets(base.convention);
  std::vector<PlanOptions> blocks;
  double identity_single_s = 0;
  std::vector<double> identity_stand(3, 0.0);
  std::printf("\n%2s %9s %10s %10s %10s %11s %11s %11s %9s\n", "N", "positions", "one run s", "singles", "sum s",
              "one/sum", "per block/", "per block/", "plan s");
  std::printf("%2s %9s %10s %10s %10s %11s %11s %11s %9s\n", "", "", "", "positions", "", "", "single(id)",
              "mean single", "");
  std::vector<std::string> stand_lines;
  for (size_t n = 1; n <= mountings.size() && int(n) <= max_blocks; ++n) {
    PlanOptions o = base;
    o.Q = mountings[n - 1].second;
    blocks.push_back(o);
    const auto t0 = std::chrono::steady_clock::now();
    const MultiBlockPlan plan = ComputeMultiBlockPlan(blocks);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!plan.ok) {
      std::printf("%2zu failed: %s\n", n, plan.message.c_str());
      continue;
    }
    if (n == 1) {
      identity_single_s = plan.single_run_times[0].total_s;
      for (int k = 0; k < 3; ++k) identity_stand[size_t(k)] = BlockError(plan, 0, targets[size_t(k)].name);
    }
    std::string singles;
    for (const auto& r : plan.single_run_times) singles += (singles.empty() ? "" : "+") + std::to_string(r.positions);
    const double per_block = plan.run_time.total_s / double(n);
    std::printf("%2zu %9d %10.1f %10s %10.1f %11.3f %11.3f %11.3f %9.1f\n", n, plan.run_time.positions,
                plan.run_time.total_s, singles.c_str(), plan.single_total_s,
                plan.run_time.total_s / plan.single_total_s, per_block / identity_single_s,
                per_block / (plan.single_total_s / double(n)), seconds);
    if (!plan.exchange_status.empty())
      std::printf("   pool %d positions, pool search %d, whole-grid exchange: %s\n", plan.pool_positions,
                  plan.searched_positions, plan.exchange_status.c_str());
    std::string line = "  N=" + std::to_string(n) + ":";
    for (int k = 0; k < 3; ++k) {
      double best = -1;
      int at = 0;
      for (int b = 0; b < int(n); ++b) {
        const double e = BlockError(plan, b, targets[size_t(k)].name);
        if (e >= 0 && (best < 0 || e < best)) best = e, at = b + 1;
      }
      char buf[200];
      std::snprintf(buf, sizeof buf, "  %s %.4e (block %d) vs %.4e (x%.6f)", targets[size_t(k)].name.c_str(),
                    best * sigma, at, identity_stand[size_t(k)] * sigma, best / identity_stand[size_t(k)]);
      line += buf;
    }
    stand_lines.push_back(line);
    if (n == mountings.size() || int(n) == max_blocks)
      for (size_t b = 0; b < n; ++b)
        if (const auto& j = plan.single_plans[b].joint)
          std::printf("   single plan of block %zu: %d positions, lower bound %d (over %s)\n", b + 1,
                      plan.single_run_times[b].positions, j->lower_bound, j->LowerBoundScope().c_str());
    std::fflush(stdout);
  }
  std::printf("\nstand errors: best guaranteed bound over the blocks vs the identity block's single run (rad):\n");
  for (const auto& l : stand_lines) std::printf("%s\n", l.c_str());
  return 0;
}
