// A new run's plan: see run_plan_source.hpp.
#include "standcal/run/run_plan_source.hpp"

#include <fmt/format.h>

#include <filesystem>

#include "standcal/estimator/plan_cache.hpp"

namespace standcal::run {

std::string PlanCacheDir(const settings::DaemonConfig& config, const std::string& data_dir) {
  return config.store.plan_cache_dir.empty() ? (std::filesystem::path(data_dir) / "plan-cache").string()
                                             : config.store.plan_cache_dir;
}

estimator::Plan ComputeRunPlan(const settings::DaemonConfig& config, const std::string& data_dir,
                               std::string& provenance) {
  estimator::JointPlanner planner(estimator::PlanCacheOptions{{PlanCacheDir(config, data_dir)}});
  estimator::PlanProvenance how;
  estimator::Plan plan = planner.Obtain(config.plan, &how);
  const std::string seconds = fmt::format("{:.1f} s", how.wall_seconds);
  if (!plan.joint)
    provenance = std::string("computed in ") + seconds;
  else if (how.from_cache)
    provenance = "from the plan cache " + how.file + ", proved in " + seconds +
                 " (own optima computed again, every target re-solved on its positions)";
  else
    provenance = std::string("computed in ") + seconds + (how.file.empty() ? "" : ", cached in " + how.file);
  if (!how.note.empty()) provenance += "; " + how.note;
  return plan;
}

void OrderForRun(estimator::Plan& plan, const settings::DaemonConfig& config) {
  // Shortest expected move time from the axes' speed/acceleration limits
  // (plan.speed_deg_s, plan.accel_deg_s2); a joint plan comes ordered.
  if (config.run.order == "nearest" && !plan.run_time)
    plan.positions = estimator::OrderForMoveTime(plan.positions, config.plan.motion);
  plan.run_time = estimator::ExpectedRunTime(plan.positions, config.plan.motion);
  // A cached joint plan's union was timed with the per-position times of the
  // run that computed it (they are not part of the cache key).
  if (plan.joint)
    plan.joint->union_run_time = estimator::WithPerPositionTimes(plan.joint->union_run_time, config.plan.motion);
}

}  // namespace standcal::run
