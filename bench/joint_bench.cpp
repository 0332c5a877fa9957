// bench_joint [CONFIG] [--tolerance T ...] [--milp-seconds S] [--exchange-seconds S]
//
// The joint plan on the paper's setup (default
// config/paper-2022.yaml, 1° grid, all 18 targets of A1): for each tolerance
// (default 0 and 0.05) the number of positions next to the union of the
// per-target plans, the lower bound, and every target's guaranteed error
// re-solved on the chosen positions next to its own optimum; then the
// expected run time (moves + settle + dwell) of
//   - the joint plan in its optimised order (OrderForMoveTime),
//   - the joint plan in sorted order (the plan's unordered order),
//   - the joint plan in nearest-neighbour order,
//   - the union of per-target plans in sorted order and optimised order,
// all measured in the same run with the same motion limits (plan: keys).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "standcal/config/section.hpp"
#include "standcal/estimator/plan.hpp"

using namespace standcal::estimator;

namespace {
double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
std::vector<std::pair<double, double>> Points(const std::vector<PlanPosition>& ps) {
  std::vector<std::pair<double, double>> out;
  for (const auto& p : ps) out.push_back({p.alpha_deg, p.beta_deg});
  return out;
}
RunTime NearestNeighbourTime(const std::vector<PlanPosition>& ps, const MotionOptions& m) {
  const auto pts = Points(ps);
  const int n = int(pts.size());
  CostMatrix c(n + 1, std::vector<double>(n + 1, 0.0));
  auto at = [&](int i) { return i == 0 ? std::pair<double, double>{0, 0} : pts[i - 1]; };
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) c[i][j] = MoveTime(m, at(i).first, at(i).second, at(j).first, at(j).second);
  std::vector<std::pair<double, double>> ordered;
  for (int v : NearestNeighbourOrder(c)) ordered.push_back(pts[v - 1]);
  return ExpectedRunTime(ordered, m);
}
void PrintTime(const char* what, const RunTime& r, double reference) {
  std::printf("  %-44s %3d positions  moves %8.1f s  settle %6.1f s  dwell %7.1f s  total %8.1f s  (%.3fx)\n", what,
              r.positions, r.moves_s, r.settle_s, r.dwell_s, r.total_s, r.total_s / reference);
}
}  // namespace

int main(int argc, char** argv) {
  std::string config = std::string(STANDCAL_SOURCE_DIR) + "/config/paper-2022.yaml";
  std::vector<double> tolerances;
  double milp_seconds = 30;
  double exchange_seconds = -1;  // < 0: the configuration's (default 60 s)
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--tolerance") && i + 1 < argc)
      tolerances.push_back(std::atof(argv[++i]));
    else if (!std::strcmp(argv[i], "--milp-seconds") && i + 1 < argc)
      milp_seconds = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--exchange-seconds") && i + 1 < argc)
      exchange_seconds = std::atof(argv[++i]);
    else
      config = argv[i];
  }
  if (tolerances.empty()) tolerances = {0.0, 0.05};
  const PlanOptions base = PlanOptions::FromYaml(standcal::config::Section::LoadFile(config));
  std::printf(
      "bench_joint: %s, grid step %g/%g deg, motion speed [%g, %g] deg/s, accel [%g, %g] deg/s^2, "
      "settle %g s, dwell %g s per position, Cbc limit %g s, exchange limit %g s\n",
      config.c_str(), base.grid.alpha.step_deg, base.grid.beta.step_deg, base.motion.speed_deg_s[0],
      base.motion.speed_deg_s[1], base.motion.accel_deg_s2[0], base.motion.accel_deg_s2[1], base.motion.settle_s,
      base.motion.dwell_s, milp_seconds, exchange_seconds >= 0 ? exchange_seconds : base.joint.exchange_time_limit_s);
  PlanOptions own_options = base;
  own_options.joint.joint = false;
  auto t0 = std::chrono::steady_clock::now();
  const Plan own = ComputePlan(own_options);
  std::printf("per-target plans: %s (%.2f s)\n", own.summary.BriefReport().c_str(), Since(t0));
  const RunTime union_sorted = ExpectedRunTime(own.positions, base.motion);
  const RunTime union_ordered = ExpectedRunTime(OrderForMoveTime(own.positions, base.motion), base.motion);
  for (double tol : tolerances) {
    PlanOptions o = base;
    o.joint.joint = true;
    o.joint.tolerance = tol;
    o.joint.milp_time_limit_s = milp_seconds;
    if (exchange_seconds >= 0) o.joint.exchange_time_limit_s = exchange_seconds;
    t0 = std::chrono::steady_clock::now();
    const Plan plan = ComputePlan(o);
    const double seconds = Since(t0);
    std::printf("\n== joint plan, tolerance %g: %s ==\n", tol, plan.summary.ok ? "OK" : plan.summary.message.c_str());
    if (!plan.joint) continue;
    const JointReport& j = *plan.joint;
    std::string bound_targets;
    for (const auto& t : j.lower_bound_targets) bound_targets += (bound_targets.empty() ? "" : ", ") + t;
    std::printf(
        "positions %zu (union of per-target plans %d); lower bound %d (%s; MILP over %s: %s); pool %d "
        "positions, %ld (target, candidate, sign) columns; best of %d greedy restarts %d; %.2f s total "
        "(joint %.2f s)\n",
        plan.positions.size(), j.union_positions, j.lower_bound, j.LowerBoundScope().c_str(), bound_targets.c_str(),
        j.milp_status.c_str(), j.pool_positions, j.pool_columns, j.restarts, j.heuristic_positions, seconds, j.seconds);
    const std::string exchange =
        j.exchange_status.empty() ? "not run (tolerance 0)"
                                  : (j.exchange_positions ? std::to_string(j.exchange_positions) : "no smaller set") +
                                        " (" + j.exchange_status + ")";
    std::printf("stages: greedy %d; exact stage %s; whole-grid exchange %s\n", j.heuristic_positions,
                j.milp_positions ? std::to_string(j.milp_positions).c_str() : "no smaller set", exchange.c_str());
    std::printf("  %-24s %14s %14s %10s\n", "target", "own optimum", "joint", "ratio");
    double worst = 0;
    for (const auto& t : j.targets) {
      std::printf("  %-24s %14.10f %14.10f %10.7f\n", t.name.c_str(), t.own_optimum, t.joint_error, t.ratio);
      worst = std::max(worst, t.ratio);
    }
    std::printf("  worst ratio %.7f (allowed %.7f)\n", worst, 1 + tol);
    std::vector<PlanPosition> sorted = plan.positions;
    std::sort(sorted.begin(), sorted.end(), [](const PlanPosition& a, const PlanPosition& b) {
      return a.alpha_deg != b.alpha_deg ? a.alpha_deg < b.alpha_deg : a.beta_deg < b.beta_deg;
    });
    const RunTime ordered = *plan.run_time;
    std::printf("expected run time (ratio to the joint plan's optimised order):\n");
    PrintTime("joint, optimised order (plan.yaml)", ordered, ordered.total_s);
    PrintTime("joint, sorted order", ExpectedRunTime(sorted, o.motion), ordered.total_s);
    PrintTime("joint, nearest neighbour only", NearestNeighbourTime(plan.positions, o.motion), ordered.total_s);
    PrintTime("union of per-target plans, sorted order", union_sorted, ordered.total_s);
    PrintTime("union of per-target plans, nearest neighbour", NearestNeighbourTime(own.positions, o.motion),
              ordered.total_s);
    PrintTime("union of per-target plans, optimised order", union_ordered, ordered.total_s);
    std::printf("  moves only: joint optimised %.1f s vs sorted %.1f s (%.2fx) vs NN %.1f s (%.2fx)\n", ordered.moves_s,
                ExpectedRunTime(sorted, o.motion).moves_s, ExpectedRunTime(sorted, o.motion).moves_s / ordered.moves_s,
                NearestNeighbourTime(plan.positions, o.motion).moves_s,
                NearestNeighbourTime(plan.positions, o.motion).moves_s / ordered.moves_s);
    std::printf("  order:");
    for (const auto& p : plan.positions) std::printf(" (%g,%g)", p.alpha_deg, p.beta_deg);
    std::printf("\n");
    std::fflush(stdout);
  }
  return 0;
}
