// `standcal plan` of a configuration with several blocks (`blocks:`,
// docs/configuration.md "Several blocks"): one set of stand positions for
// every block on the fixture, each block's targets re-solved and
// dual-certified on it (multi_block_plan.hpp). Writes DIR/blocks.yaml (the
// shared positions, the predicted bench time against the single-block runs,
// the stand errors' best bound) and, per block, DIR/<SERIAL>/plan.yaml and
// DIR/<SERIAL>/admissible.svg: a block's plan.yaml is the plan `run.plan_file`
// of a single-block run of that block would take.
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>

#include <cstdio>
#include <filesystem>

#include "cli_plan_blocks.hpp"
#include "standcal/common/atomic_file.hpp"
#include "standcal/estimator/multi_block_plan.hpp"
#include "standcal/report/plan_figure.hpp"
#include "standcal/run/exit_codes.hpp"

namespace standcal::cli {

namespace {
namespace fs = std::filesystem;

std::string MountingText(const Eigen::Matrix3d& Q) {
  std::string s = "[";
  for (int r = 0; r < 3; ++r) {
    s += r ? ", [" : "[";
    for (int c = 0; c < 3; ++c) s += fmt::format("{}{:.6g}", c ? ", " : "", std::abs(Q(r, c)) < 1e-15 ? 0.0 : Q(r, c));
    s += "]";
  }
  return s + "]";
}

double WorstRatio(const estimator::Plan& plan) {
  double worst = 0;
  if (plan.joint)
    for (const auto& t : plan.joint->targets) worst = std::max(worst, t.ratio);
  return worst;
}

std::string BlocksYaml(const std::vector<settings::BlockPlanEntry>& entries, const estimator::MultiBlockPlan& plan) {
  YAML::Emitter e;
  e.SetDoublePrecision(10);
  e << YAML::BeginMap;
  e << YAML::Key << "positions" << YAML::Value << YAML::BeginSeq;
  for (const auto& p : plan.positions) e << YAML::Flow << YAML::BeginSeq << p.alpha_deg << p.beta_deg << YAML::EndSeq;
  e << YAML::EndSeq;
  e << YAML::Key << "bench_time" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "predicted_s" << YAML::Value << plan.run_time.total_s;
  e << YAML::Key << "single_runs_s" << YAML::Value << plan.single_total_s;
  e << YAML::Key << "ratio_to_single_runs" << YAML::Value
    << (plan.single_total_s > 0 ? plan.run_time.total_s / plan.single_total_s : 0.0);
  e << YAML::EndMap;
  e << YAML::Key << "blocks" << YAML::Value << YAML::BeginSeq;
  for (size_t b = 0; b < entries.size(); ++b) {
    e << YAML::BeginMap << YAML::Key << "serial" << YAML::Value << entries[b].serial;
    e << YAML::Key << "plan" << YAML::Value << (fs::path(entries[b].serial) / "plan.yaml").string();
    e << YAML::Key << "worst_ratio_to_own_optimum" << YAML::Value << WorstRatio(plan.blocks[b]);
    e << YAML::Key << "single_run" << YAML::Value << YAML::BeginMap << YAML::Key << "positions" << YAML::Value
      << plan.single_run_times[b].positions << YAML::Key << "predicted_s" << YAML::Value
      << plan.single_run_times[b].total_s << YAML::EndMap;
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
  // The stand's errors: every block bounds them; the run reports the
  // intersection of the blocks' intervals, at most the best block's bound.
  e << YAML::Key << "stand" << YAML::Value << YAML::BeginMap;
  const auto targets = estimator::Targets(entries.front().plan.convention);
  for (int k = 0; k < 3; ++k) {
    double best = -1;
    size_t at = 0;
    for (size_t b = 0; b < entries.size(); ++b) {
      const double v = estimator::BlockError(plan, int(b), targets[size_t(k)].name);
      if (v >= 0 && (best < 0 || v < best)) best = v, at = b;
    }
    e << YAML::Key << targets[size_t(k)].name << YAML::Value << YAML::BeginMap << YAML::Key << "best_error_sigma"
      << YAML::Value << best << YAML::Key << "block" << YAML::Value << entries[at].serial << YAML::EndMap;
  }
  e << YAML::EndMap << YAML::EndMap;
  return std::string(
             "# The shared plan of the blocks on the fixture (standcal plan; docs/configuration.md, "
             "\"Several blocks\")\n") +
         e.c_str() + "\n";
}
}  // namespace

int PlanSeveralBlocks(const std::vector<settings::BlockPlanEntry>& entries, const std::string& out_dir) {
  std::printf(
      "Several blocks (blocks:, %zu): one set of stand positions for all of them, every block's targets "
      "re-solved and certified on it\n",
      entries.size());
  for (const auto& b : entries)
    std::printf("  block %s (%s): mounting Q = %s\n", b.serial.c_str(), b.key.c_str(), MountingText(b.plan.Q).c_str());
  std::fflush(stdout);
  std::vector<estimator::PlanOptions> options;
  for (const auto& b : entries) options.push_back(b.plan);
  const estimator::MultiBlockPlan plan = estimator::ComputeMultiBlockPlan(options);
  if (!plan.ok) {
    std::fprintf(stderr, "standcal plan: no shared plan: %s\n", plan.message.c_str());
    return run::kExitFailed;
  }
  std::printf("\n%-20s %10s %14s %12s\n", "block", "positions", "single run s", "worst ratio");
  for (size_t b = 0; b < entries.size(); ++b)
    std::printf("%-20s %10d %14.1f %12.6f\n", entries[b].serial.c_str(), plan.single_run_times[b].positions,
                plan.single_run_times[b].total_s, WorstRatio(plan.blocks[b]));
  std::printf(
      "(positions and run time of each block's own single-block plan; worst ratio: the block's worst "
      "target on the shared positions / its own optimum)\n");
  std::printf(
      "\nShared plan: %zu positions, predicted %.1f s (moves %.1f + settle %.1f + dwell %.1f); the %zu "
      "single-block runs: %.1f s; one run / their sum = %.3f; computed in %.1f s\n",
      plan.positions.size(), plan.run_time.total_s, plan.run_time.moves_s, plan.run_time.settle_s,
      plan.run_time.dwell_s, entries.size(), plan.single_total_s,
      plan.single_total_s > 0 ? plan.run_time.total_s / plan.single_total_s : 0.0, plan.seconds);
  std::printf(
      "Note: `standcal run` measures one block in this version; it refuses this file before storing "
      "anything. Each block's plan.yaml below is the plan of a single-block run of that block.\n");

  std::vector<std::string> written;
  auto write = [&](const fs::path& path, const std::string& text) {
    if (Status s = WriteFileAtomically(path, text); !s) {
      std::fprintf(stderr, "standcal plan: %s\n", s.error().message.c_str());
      return false;
    }
    written.push_back(path.string());
    return true;
  };
  for (size_t b = 0; b < entries.size(); ++b) {
    const fs::path dir = fs::path(out_dir) / entries[b].serial;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) {
      std::fprintf(stderr, "standcal plan: cannot create %s: %s\n", dir.c_str(), ec.message().c_str());
      return run::kExitFailed;
    }
    if (!write(dir / "plan.yaml", estimator::PlanToYaml(plan.blocks[b]))) return run::kExitFailed;
    estimator::Grid figure_grid = entries[b].plan.grid;
    const long kFigurePoints = 500000;
    if (figure_grid.NumPoints() > kFigurePoints) {
      const int factor = int(std::ceil(std::sqrt(double(figure_grid.NumPoints()) / kFigurePoints)));
      figure_grid.alpha.step_deg *= factor;
      figure_grid.beta.step_deg *= factor;
    }
    const auto set = estimator::BuildAdmissibleSet(figure_grid, entries[b].plan.Q, entries[b].plan.bounds);
    if (!write(dir / "admissible.svg", report::AdmissibleFigureSvg(set, plan.blocks[b]))) return run::kExitFailed;
  }
  if (!write(fs::path(out_dir) / "blocks.yaml", BlocksYaml(entries, plan))) return run::kExitFailed;
  std::printf("Wrote");
  for (const auto& w : written) std::printf(" %s", w.c_str());
  std::printf("\n");
  return run::kExitOk;
}

}  // namespace standcal::cli
