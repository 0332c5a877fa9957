#pragma once
// Several blocks in one run (docs/estimator.md §Several blocks): N blocks sit
// on the fixture together, each with its own mounting Q_b and block bounds;
// the stand errors are shared and every block is read at every position. Each
// block is estimated by its own 18-parameter problem (MODEL.md §3 with Q_b) on
// its own readings, so the stand errors get one guaranteed interval per block
// and their intersection is guaranteed too: the stand's bound is the smallest
// of the blocks' bounds.
//
// The plan is one set of stand positions such that every target of every block
// stays within (1 + plan.tolerance)× that block's own optimum on the full grid,
// every block's targets re-solved and dual-certified on exactly those positions
// (ResolveOnPoints, joint_plan.hpp).
//
// Method (multi_block/multi_block_plan.cpp): each block's own optima and its
// single-block joint plan (ComputePlan with plan.joint); a pool of positions:
// the union of the single plans, every own optimal support, and the positions
// tight for the most (block, target) pairs; one feasibility LP per (block,
// target) over its columns in the pool, exactly as the single-block search
// (joint_plan.hpp, step 3), and randomised greedy removal from the pool
// (fixed seed; the first restarts keep one block's single plan to the end),
// then a plateau local search of swap moves; the smallest set; then the
// whole-grid exchange of joint_exchange.hpp over every block's targets at once
// (positions anywhere on the grid, priced by the violated (block, target)
// pairs' duals, accepted by exact subset LPs), from that set and from the
// single plans' union; then every block re-solved on the chosen positions. The union of the single plans is always
// within tolerance, so it is the fallback.
#include <string>
#include <vector>

#include "standcal/common/result.hpp"
#include "standcal/estimator/plan.hpp"

namespace standcal::estimator {

inline constexpr int kMaxBlocks = 8;

struct MultiBlockPlan {
  bool ok = false;
  std::string message;
  // Shared, in visiting order (options.motion): the union of every block's
  // estimators' supports, targets named "block<b>.<name>" (1-based b), groups
  // of all blocks together.
  std::vector<PlanPosition> positions;
  std::vector<Plan> blocks;  // each block's plan on exactly these positions, every target certified
  RunTime run_time;          // the shared positions' expected run time
  // For comparison: each block's own single-block plan (ComputePlan) and its
  // expected run time, and their sum.
  std::vector<Plan> single_plans;
  std::vector<RunTime> single_run_times;
  double single_total_s = 0;
  int pool_positions = 0;       // positions of the search's pool
  int searched_positions = 0;   // positions the pool search found (before the exchange)
  std::string exchange_status;  // the whole-grid exchange's ("" when it did not run)
  double seconds = 0;           // wall seconds of the whole computation
};

// One PlanOptions per block: Q, bounds.u12/u13/u23 and envelope may differ;
// grid, convention, sigma, solver, plan (joint) and motion options and
// bounds.v_max must be equal (the stand is shared). Names the first that differs.
[[nodiscard]] Status ValidateMultiBlock(const std::vector<PlanOptions>& blocks);

// How hard the shared plan searches, and what it keeps exact.
struct MultiBlockOptions {
  // Swap moves of the plateau local search after the greedy restarts (0: none).
  int swap_moves = 3000;
  // plan.tolerance > 0: keep the stand targets (κ, Δα − α*, ε: those whose a
  // touches only x̄_1..3) of the first block at their own optimum, so the
  // stand's bound (the best block's) is never wider than a single run of
  // that block gives. List the reference block first.
  bool stand_at_optimum = true;
  // The whole-grid exchange for all blocks at once after the pool search, at
  // plan.tolerance > 0 (plan.exchange_time_limit_s; N × plan.exchange_max_moves
  // moves; none when the time limit is 0).
  bool exchange = true;
};

// The shared plan of 1–kMaxBlocks blocks. With one block the result is
// ComputePlan's (same positions; stand_at_optimum does not apply). With
// plan.joint false every block keeps its per-target plans and the positions
// are their union.
MultiBlockPlan ComputeMultiBlockPlan(const std::vector<PlanOptions>& blocks, const MultiBlockOptions& search = {});

// Whether target a is a stand error's: a touches only x̄_1..3 (κ, Δα − α*, ε).
bool IsStandTarget(const Vector18& a);

// Block b's guaranteed error of target `name` on the plan (Σ|w|, units of σ;
// < 0 when the block has no such target).
double BlockError(const MultiBlockPlan& plan, int b, const std::string& name);

}  // namespace standcal::estimator
