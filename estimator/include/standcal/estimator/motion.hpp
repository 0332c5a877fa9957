#pragma once
// Stand motion and visiting order: the trapezoidal move time of
// each axis, the expected run time of an ordered plan, and an open-path TSP
// heuristic from the stand's start (0°, 0°) that minimises the total move time.
//
// Both axes move together; a move takes as long as the slower axis. Encoders
// are multi-turn: 0° and 360° are different targets, no wrap-around shortcut.
#include <array>
#include <string>
#include <utility>
#include <vector>

#include "standcal/common/result.hpp"

namespace standcal::estimator {

// `plan: {speed_deg_s: [α, β], accel_deg_s2: [α, β], settle_s, dwell_s}`.
// Defaults: the simulator's StandOptions limits (sim/include/standcal/sim/options.hpp)
// and the daemon's run.settle_time_s / run.dwell_s defaults. A run takes
// settle, block settle and dwell from its `run:` keys (docs/daemon.md).
// All times are stand seconds (the stand's own clock; a simulator's runs
// time_scale × faster on the wall).
struct MotionOptions {
  std::array<double, 2> speed_deg_s{20.0, 30.0};
  std::array<double, 2> accel_deg_s2{40.0, 60.0};
  double settle_s = 2.0;  // per position, after the move
  double dwell_s = 10.0;  // acquisition per position
  // Per position after the encoders settled, before the dwell: the block's
  // settle (run.block_settle_min_s + 2 × run.block_settle_window_s, the least
  // the settle test can take); no `plan:` key, 0 for `standcal plan`.
  double block_settle_s = 0.0;
  [[nodiscard]] Status Validate() const;
};

// Time of a rest-to-rest trapezoidal (or triangular) move over `distance_deg`
// with speed limit v and acceleration limit a: d/v + v/a when d ≥ v²/a, else 2√(d/a).
double TrapezoidMoveTime(double distance_deg, double speed_deg_s, double accel_deg_s2);
// Both axes together: the slower axis decides.
double MoveTime(const MotionOptions& motion, double alpha0_deg, double beta0_deg, double alpha1_deg, double beta1_deg);

// Predicted bench time of an ordered plan, stand seconds: the moves from
// (0°, 0°) through every position, and per position the settle, block settle
// and dwell times.
struct RunTime {
  double moves_s = 0, settle_s = 0, dwell_s = 0, total_s = 0;
  double block_settle_s = 0;
  int positions = 0;
};
// Expected run time visiting `points` (α, β in degrees) in the given order from (0, 0).
RunTime ExpectedRunTime(const std::vector<std::pair<double, double>>& points, const MotionOptions& motion);
// The same order with other per-position times (settle, block settle, dwell
// of `motion`): the moves are kept (they depend on the path and the speeds only).
RunTime WithPerPositionTimes(const RunTime& r, const MotionOptions& motion);

// Open-path ordering on a symmetric cost matrix `cost` of size (n+1)×(n+1),
// node 0 being the fixed start; an order is a permutation of 1..n.
using CostMatrix = std::vector<std::vector<double>>;
double PathCost(const CostMatrix& cost, const std::vector<int>& order);
std::vector<int> NearestNeighbourOrder(const CostMatrix& cost);
// 2-opt + Or-opt (segments of 1–3, either direction) until no move improves;
// never returns a costlier order than its input.
std::vector<int> ImproveOrder(const CostMatrix& cost, std::vector<int> order);
// The best order found: exact (Held–Karp) for n ≤ 12, otherwise nearest
// neighbour + ImproveOrder followed by an iterated local search (double-bridge
// kicks, fixed seed, `iterations` kicks) — deterministic.
std::vector<int> BestOrder(const CostMatrix& cost, int iterations = 2000);

// The permutation of `points` (indices into it) minimising total move time from (0, 0).
std::vector<int> OrderPointsForMoveTime(const std::vector<std::pair<double, double>>& points,
                                        const MotionOptions& motion);

}  // namespace standcal::estimator
