// `standcal plan --config FILE --out DIR [--solver fast|clp|ipopt]`
// Writes DIR/plan.yaml and DIR/admissible.svg (contracts) and prints
// the table of targets, guaranteed errors and positions. A file with several
// blocks (`blocks:`) gets their shared plan instead (cli_plan_blocks.cpp).
#include <fmt/format.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "cli.hpp"
#include "cli_plan_blocks.hpp"
#include "command_line.hpp"
#include "standcal/common/atomic_file.hpp"
#include "standcal/estimator/plan.hpp"
#include "standcal/estimator/plan_cache.hpp"
#include "standcal/report/plan_figure.hpp"
#include "standcal/settings/config_file.hpp"

namespace standcal::cli {

namespace {

void PrintPlanTable(const estimator::Plan& plan) {
  const bool has_sigma = plan.options.sigma.has_value();
  std::printf("\n%-24s %8s  %-14s %6s  %s\n", "target", "unit", "guaranteed", "points", "groups");
  std::printf("%-24s %8s  %-14s %6s\n", "", "", has_sigma ? "error (sigma)" : "error (sigma)", "");
  for (const auto& t : plan.targets) {
    std::string groups;
    for (int g = 0; g < 3; ++g)
      for (const auto& w : t.weights)
        if (w.group == g) {
          groups += (groups.empty() ? "" : ",") + std::to_string(g + 1);
          break;
        }
    std::printf("%-24s %8s  %-14.6f %6zu  %s", t.target.name.c_str(), t.target.unit.c_str(), t.guaranteed_error,
                t.weights.size(), groups.c_str());
    if (has_sigma) std::printf("   = %.3g %s", t.guaranteed_error * *plan.options.sigma, t.target.unit.c_str());
    if (t.status != estimator::SolveStatus::kOptimal) std::printf("   %s", t.message.c_str());
    std::printf("\n");
  }
  if (!plan.joint) {
    std::printf("\n%zu distinct stand positions in the union of the targets' plans.\n", plan.positions.size());
    return;
  }
  // Joint plan: every target re-solved on the chosen positions, next to its own optimum.
  const estimator::JointReport& j = *plan.joint;
  std::printf("\nJoint plan (tolerance %g): every target uses every admissible group at the chosen positions\n",
              j.tolerance);
  std::printf("%-24s %14s %14s %10s\n", "target", "own optimum", "joint", "ratio");
  for (const auto& t : j.targets)
    std::printf("%-24s %14.10f %14.10f %10.7f\n", t.name.c_str(), t.own_optimum, t.joint_error, t.ratio);
  std::printf("\n%-34s %10s %14s\n", "", "positions", "run time (s)");
  if (plan.run_time)
    std::printf("%-34s %10zu %14.1f   (moves %.1f + settle %.1f + dwell %.1f)\n", "joint plan, optimised order",
                plan.positions.size(), plan.run_time->total_s, plan.run_time->moves_s, plan.run_time->settle_s,
                plan.run_time->dwell_s);
  std::printf("%-34s %10d %14.1f   (moves %.1f + settle %.1f + dwell %.1f)\n", "union of per-target plans",
              j.union_positions, j.union_run_time.total_s, j.union_run_time.moves_s, j.union_run_time.settle_s,
              j.union_run_time.dwell_s);
  std::string bound_targets;
  for (const auto& t : j.lower_bound_targets) bound_targets += (bound_targets.empty() ? "" : ", ") + t;
  std::printf(
      "lower bound on the number of positions: %d%s (%s; MILP over %s: %s); candidate pool %d positions; "
      "best of %d greedy restarts %d%s\n",
      j.lower_bound, j.proven_optimal ? ", so the plan is optimal" : "", j.LowerBoundScope().c_str(),
      bound_targets.c_str(), j.milp_status.c_str(), j.pool_positions, j.restarts, j.heuristic_positions,
      j.milp_positions ? (", exact stage " + std::to_string(j.milp_positions)).c_str() : "");
  if (!j.exchange_status.empty())
    std::printf("whole-grid exchange: %s%s\n", j.exchange_status.c_str(),
                j.exchange_positions ? (", found " + std::to_string(j.exchange_positions) + " positions").c_str() : "");
}

}  // namespace

int PlanCommand(const PlanArgs& args) {
  const std::string &config_path = args.config, &out_dir = args.out_dir, &solver = args.solver,
                    &data_dir = args.data_dir;
  const bool union_plan = args.union_plan;
  // --solver is one of fast|clp|ipopt already (command_line.cpp).
  if (config_path.empty() || out_dir.empty()) return UsageError("plan", "--config FILE and --out DIR are required");

  // The run's defaults (docs/daemon.md §6, Plan), so that the preview is the
  // plan the run of the same file measures.
  estimator::PlanOptions options;
  std::vector<settings::BlockPlanEntry> blocks;
  std::string cache_dir;
  bool accuracy_driven = false;
  try {
    const auto root = config::Section::LoadFile(config_path);
    settings::RejectUnknownTopLevelKeys(root);
    options = estimator::PlanOptions::FromYaml(root, estimator::PlanOptions::kAdmissibilityScanMaxPoints,
                                               estimator::PlanDefaults::ForRun());
    blocks = settings::ReadBlockEntries(root, options, "block");
    options = blocks.front().plan;
    const config::Section store = root.Child("store");
    if (store.IsDefined() && store.Has("plan_cache_dir"))
      cache_dir = store.String("plan_cache_dir");
    else if (!data_dir.empty())
      cache_dir = (std::filesystem::path(data_dir) / "plan-cache").string();
    else if (store.IsDefined() && store.Has("data_dir"))
      cache_dir = (std::filesystem::path(store.String("data_dir")) / "plan-cache").string();
    accuracy_driven = root.Child("accuracy").IsDefined();
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "standcal plan: configuration error: %s\n", e.what());
    return run::kExitUsage;
  }
  if (solver == "ipopt") options.solver.kind = estimator::SolverKind::kIpopt;
  if (solver == "clp") options.solver.kind = estimator::SolverKind::kClp;
  if (solver == "fast") options.solver.kind = estimator::SolverKind::kFast;

  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) {
    std::fprintf(stderr, "standcal plan: cannot create output directory %s: %s\n", out_dir.c_str(),
                 ec.message().c_str());
    return run::kExitFailed;
  }
  if (blocks.size() > 1) {
    for (auto& b : blocks) {
      b.plan.solver.kind = options.solver.kind;
      if (union_plan) b.plan.joint.joint = false;
    }
    return PlanSeveralBlocks(blocks, out_dir);
  }

  std::printf(
      "Computing the optimal plan: convention %s, grid alpha [%g, %g] step %g, beta [%g, %g] step %g, solver %s\n",
      estimator::ToString(options.convention), options.grid.alpha.start_deg, options.grid.alpha.stop_deg,
      options.grid.alpha.step_deg, options.grid.beta.start_deg, options.grid.beta.stop_deg, options.grid.beta.step_deg,
      estimator::ToString(options.solver.kind));
  std::fflush(stdout);
  if (union_plan) options.joint.joint = false;
  if (options.joint.joint)
    std::printf(
        "The plan `standcal run --config %s` measures: a joint plan (plan.search %s, tolerance %g); "
        "--union gives the per-target union\n",
        config_path.c_str(), estimator::ToString(options.joint.search), options.joint.tolerance);
  else
    std::printf("The per-target plans' union%s\n",
                union_plan
                    ? " (--union; `standcal run` of this file measures the joint plan unless plan.joint is false)"
                    : " (plan.joint: false): the plan `standcal run` of this file measures");
  if (accuracy_driven)
    std::printf(
        "Note: this file's run chooses its plan and dwell by `accuracy:` (docs/daemon.md §6); this is the "
        "plan of its `plan:` section alone\n");
  std::fflush(stdout);
  estimator::PlanCacheOptions cache;
  if (!cache_dir.empty()) cache.dirs.push_back(cache_dir);
  estimator::JointPlanner planner(cache);
  estimator::PlanProvenance how;
  const estimator::Plan plan = planner.Obtain(options, &how);
  if (options.joint.joint) {
    std::string where;
    if (how.from_cache)
      where = "from the plan cache " + how.file + ", proved in ";
    else
      where = "computed in ";
    where += fmt::format("{:.1f} s", how.wall_seconds);
    if (!how.from_cache)
      where += how.file.empty() ? (cache_dir.empty() ? " (no plan cache: store.plan_cache_dir, --data-dir or "
                                                       "store.data_dir names the run's)"
                                                     : "")
                                : ", cached in " + how.file + " for the run";
    if (!how.note.empty()) where += "; " + how.note;
    std::printf("Joint plan %s\n", where.c_str());
  }
  PrintPlanTable(plan);
  std::printf("%s\n", plan.summary.BriefReport().c_str());

  const auto plan_path = std::filesystem::path(out_dir) / "plan.yaml";
  if (Status s = WriteFileAtomically(plan_path, estimator::PlanToYaml(plan)); !s) {
    std::fprintf(stderr, "standcal plan: %s\n", s.error().message.c_str());
    return run::kExitFailed;
  }
  // The figure shades admissible grid cells; on a fine grid (the fast solver
  // never builds the candidate set) it is drawn on a sub-grid of at most
  // ~500,000 points, which a 300-pixel panel cannot tell apart anyway.
  estimator::Grid figure_grid = options.grid;
  const long kFigurePoints = 500000;
  if (figure_grid.NumPoints() > kFigurePoints) {
    const int factor = int(std::ceil(std::sqrt(double(figure_grid.NumPoints()) / kFigurePoints)));
    figure_grid.alpha.step_deg *= factor;
    figure_grid.beta.step_deg *= factor;
    std::printf("admissible.svg: drawn on a %gx%g degree sub-grid\n", figure_grid.alpha.step_deg,
                figure_grid.beta.step_deg);
  }
  const auto set = estimator::BuildAdmissibleSet(figure_grid, options.Q, options.bounds);
  const auto svg_path = std::filesystem::path(out_dir) / "admissible.svg";
  if (Status s = WriteFileAtomically(svg_path, report::AdmissibleFigureSvg(set, plan)); !s) {
    std::fprintf(stderr, "standcal plan: %s\n", s.error().message.c_str());
    return run::kExitFailed;
  }
  std::printf("Wrote %s and %s\n", plan_path.c_str(), svg_path.c_str());
  return plan.summary.ok ? run::kExitOk : run::kExitFailed;
}

}  // namespace standcal::cli
