#pragma once
// Where a new run's plan comes from, and its order. Without run.plan_file the
// configured plan is obtained through the joint-plan cache
// (estimator/plan_cache.hpp: a cached plan is used only once proved to
// belong to the configuration) in store.plan_cache_dir, by default
// DIR/plan-cache beside the runs; a computed joint plan is cached there.
#include <string>

#include "standcal/estimator/plan.hpp"
#include "standcal/settings/daemon_config.hpp"

namespace standcal::run {

// The run's plan (summary.ok false with the reason when there is none);
// `provenance` says where it came from and how long that took (wall time).
estimator::Plan ComputeRunPlan(const settings::DaemonConfig& config, const std::string& data_dir,
                               std::string& provenance);

// The cache directory of runs in `data_dir` (store.plan_cache_dir if set).
std::string PlanCacheDir(const settings::DaemonConfig& config, const std::string& data_dir);

// The visiting order (run.order nearest: ordered for move time unless the
// plan comes ordered, as a joint plan does) and the predicted bench time of
// that order with the run's per-position times (config.plan.motion, see RunMotion).
void OrderForRun(estimator::Plan& plan, const settings::DaemonConfig& config);

}  // namespace standcal::run
