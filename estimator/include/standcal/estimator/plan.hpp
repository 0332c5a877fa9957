#pragma once
// The calibration plan: every target's optimal guaranteed estimator over one
// admissible set, and the union of stand positions they use (each once, with
// the targets and groups that use it).
#include <optional>
#include <string>
#include <vector>

#include "standcal/common/result.hpp"
#include "standcal/config/section.hpp"
#include "standcal/estimator/admissible.hpp"
#include "standcal/estimator/envelope.hpp"
#include "standcal/estimator/guaranteed_solver.hpp"
#include "standcal/estimator/motion.hpp"

namespace standcal::estimator {

// How hard the joint plan searches (`plan.search`).
//  - thorough (`standcal plan`'s default): 100 greedy restarts, 40,000 local
//    search moves, and at tolerance 0 the exact stage over the core targets'
//    whole tight sets, which proves the plan optimal on the whole grid (or
//    bounds it) — a minute or two on the 1° grid.
//  - quick (the default of `standcal run` / `daemon`): 20 restarts, no local
//    search, and at tolerance 0 the exact stage on small reweighted pools
//    (as at tolerance > 0), exact on each within a second; its lower bound
//    holds over the pool only. Seconds on the 1° grid, with the same 27
//    positions on the paper's and the demo's bounds (docs/estimator.md).
enum class JointSearch { kThorough, kQuick };
const char* ToString(JointSearch s);

// `plan: {joint, search, tolerance, milp_time_limit_s, pool_slack, ...}`
//: the joint plan chooses one set of stand positions for all
// targets, every target using every admissible group at every chosen
// position, such that each target's guaranteed error stays within
// (1 + tolerance)× its own optimum on the full grid (joint_plan.hpp).
struct JointOptions {
  bool joint = false;  // false: the per-target plans' union (the paper's plan)
  JointSearch search = JointSearch::kThorough;
  double tolerance = 0.0;           // relative; 0 = every target at its optimum (to 1e-6)
  double milp_time_limit_s = 30.0;  // each Cbc run of the exact stage; 0 = no exact stage
  // Candidate pool: (target, candidate) pairs whose dual slack 1 − |f̄ᵀλ| is at
  // most this; < 0 = automatic (1e-6 at tolerance 0, else 2·tolerance).
  double pool_slack = -1.0;
  // Restarts of the randomised greedy removal (joint_plan.hpp); fixed seed.
  int restarts = 100;
  // Swap moves of the plateau local search after the restarts.
  int local_search_iterations = 40000;
  // Tolerance > 0: seconds of the whole-grid exchange search after the exact
  // stage (joint_exchange.cpp); 0 = no exchange stage.
  double exchange_time_limit_s = 60.0;
  // Exchange moves of that stage at most; 0 = only the time limit. A limit in
  // work makes the plan independent of the machine's load.
  int exchange_max_moves = 0;
  // The defaults of `search` (restarts, local_search_iterations,
  // exchange_time_limit_s, exchange_max_moves); the other keys override them.
  static JointOptions ForSearch(JointSearch search);
  [[nodiscard]] Status Validate() const;
};

// The defaults that depend on the command: `standcal plan` keeps the
// per-target union (`plan.joint: false`) and the thorough search; a run
// (`standcal run` / `daemon`) plans jointly with the quick search. Explicit
// `plan:` keys win in both.
struct PlanDefaults {
  bool joint = false;
  JointSearch search = JointSearch::kThorough;
  static PlanDefaults ForPlanCommand() { return {}; }
  static PlanDefaults ForRun() { return {true, JointSearch::kQuick}; }
};

// Everything a plan depends on, filled from YAML once at start-up.
struct PlanOptions {
  Grid grid;                                        // default: the paper's 1° grid
  Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();  // mounting: x_z = Q x_f
  SignBounds bounds;
  EnvelopeBounds envelope;  // bounds.scale_max, .misalignment_max, .bias_max
  Convention convention = Convention::kA1;
  std::optional<double> sigma;  // |ρ| bound, units of z (fractions of ĝ)
  SolverOptions solver;
  JointOptions joint;    // `plan:` section
  MotionOptions motion;  // `plan:` section (ordering, run time)
  [[nodiscard]] Status Validate() const;
  // Reads `grid`, `mounting`, `bounds`, `convention`, `sigma`, `solver`, `plan` from the
  // top level of `root` (other top-level keys are left to their owners).
  // Throws config::ConfigError (start-up only).
  //
  // It also refuses a grid on which some group has no admissible point; that
  // scan is done for grids of at most `admissibility_scan_max_points` points
  // (larger ones are left to the plan computation, which reports the same).
  // Only the fuzz target lowers the limit, to bound its work per input.
  static constexpr long kAdmissibilityScanMaxPoints = 4'000'000;
  static PlanOptions FromYaml(const config::Section& root,
                              long admissibility_scan_max_points = kAdmissibilityScanMaxPoints,
                              PlanDefaults defaults = PlanDefaults::ForPlanCommand());
  // One block of several on the fixture (an entry of `blocks:`): `shared`'s
  // grid, stand bounds (v_max), convention, σ, solver and plan, with the
  // entry's `mounting` (required) and its own `bounds` (u_max, scale_max,
  // misalignment_max, bias_max; a key not given keeps `shared`'s). The stand's
  // v_max is not a block's. Throws config::ConfigError naming the entry.
  static PlanOptions ForBlock(const PlanOptions& shared, const config::Section& entry,
                              long admissibility_scan_max_points = kAdmissibilityScanMaxPoints);
};

struct PlanPosition {
  double alpha_deg = 0;
  double beta_deg = 0;
  std::vector<std::string> targets;  // names of the targets that use it
  std::vector<int> groups;           // 0-based groups used here (sorted, unique)
};

struct PlanSummary {
  bool ok = false;
  std::string message;
  long grid_points = 0;
  long candidates = 0;
  std::array<long, 3> candidates_per_group{0, 0, 0};
  int targets_solved = 0;
  int positions = 0;
  double admissible_seconds = 0;
  double solve_seconds = 0;
  std::string BriefReport() const;
};

// What the joint plan found (only when options.joint.joint).
struct JointTargetReport {
  std::string name;
  double own_optimum = 0;  // Σ|w| of the target's own plan on the full grid
  double joint_error = 0;  // Σ|w| re-solved on the chosen positions only
  double ratio = 0;        // joint_error / own_optimum
};
struct JointReport {
  double tolerance = 0;
  int pool_positions = 0;       // positions of the candidate pool
  long pool_columns = 0;        // (target, candidate) pairs in the pool
  int heuristic_positions = 0;  // best of the randomised greedy removals (before the local search)
  int restarts = 0;             // greedy restarts run
  int milp_positions = 0;       // set found by the exact stage when smaller than the search's (0: none)
  int exchange_positions = 0;   // set found by the whole-grid exchange when smaller (0: none)
  std::string exchange_status;  // what the exchange did ("" when it did not run)
  int lower_bound = 0;          // positions any plan needs (MILP over lower_bound_targets)
  std::vector<std::string> lower_bound_targets;  // targets the lower-bound MILP used
  int rank_bound = 0;                            // ⌈rank of the targets' a / 3⌉: a bound at any tolerance
  // Where lower_bound holds: the whole grid (the MILP at tolerance 0, or the
  // rank bound) or only the candidate pool.
  std::string LowerBoundScope() const {
    if (pool_exact) return "whole grid (tolerance 0: the MILP's targets keep their whole tight sets)";
    if (lower_bound <= rank_bound) return "whole grid (rank bound)";
    return "the candidate pool";
  }
  bool proven_optimal = false;  // lower_bound == positions
  bool pool_exact = false;      // pool provably contains every usable candidate (tolerance 0)
  double seconds = 0;           // wall seconds of the search (of the original search for a cached plan)
  // Where the positions come from: "computed", or "cache <file>" for a
  // cached plan proved on loading (plan_cache.hpp). The search's record
  // above (lower bound, stages) is then the entry's, made for the same key.
  std::string source = "computed";
  std::string milp_status;
  std::vector<JointTargetReport> targets;
  int union_positions = 0;  // the per-target plans' union
  RunTime union_run_time;   // that union, ordered by the same method
};

struct Plan {
  PlanOptions options;
  std::vector<TargetSolution> targets;
  std::vector<PlanPosition> positions;
  PlanSummary summary;
  // Joint plans only: positions ordered for move time and the expected run time.
  std::optional<JointReport> joint;
  std::optional<RunTime> run_time;
};

// Builds the admissible set and solves every target of the convention.
Plan ComputePlan(const PlanOptions& options);
// What a joint plan starts from: every target's own optimum on the full grid
// with its dual certificate (the fast solver; `options.joint` ignored).
Plan ComputeOwnOptima(const PlanOptions& options);
// The joint plan (options.joint.joint must be true) from ComputeOwnOptima's
// result for the same grid, mounting, bounds, convention and solver.
Plan ComputeJointFromOwn(const PlanOptions& options, const Plan& own);
// The union of the targets' supports (positions compared to 1e-9°).
std::vector<PlanPosition> UnionOfPositions(const std::vector<TargetSolution>& targets);

// `positions` reordered to minimise the total move time from (0°, 0°)
// (OrderPointsForMoveTime), and the expected run time of an order.
std::vector<PlanPosition> OrderForMoveTime(const std::vector<PlanPosition>& positions, const MotionOptions& motion);
RunTime ExpectedRunTime(const std::vector<PlanPosition>& positions, const MotionOptions& motion);

// plan.yaml (a contract); a joint plan adds `joint:` (per-target
// errors next to their own optima) and `run_time: {moves_s, settle_s, dwell_s,
// total_s, positions, block_settle_s}`, its `positions:` being in visiting order.: `targets:` list of {name, a: {index:
// coeff}, guaranteed_error, weights: [{alpha, beta, group, weight}]}, 1-based indices and groups; `positions:` list of
// {alpha, beta, targets: [names]}. Doubles at full precision (17 significant digits) so Σ w f̄ = a holds to 1e-8 on
// reading.
std::string PlanToYaml(const Plan& plan);
// Reads a plan.yaml back (for `standcal run` with a precomputed plan). The
// positions are the union of the weights' points, in the order of the file's
// `positions:` list when that lists each of them once (else sorted).
// Throws config::ConfigError naming the file and key.
Plan PlanFromYaml(const config::Section& plan_file, const PlanOptions& options);

}  // namespace standcal::estimator
