#pragma once
// Plan: the run's positions and its store (docs/daemon.md §6, "Resume"). An
// unfinished run in the data directory is continued with its own plan.yaml
// and stored order; otherwise the plan is computed (or read from
// run.plan_file), ordered for short travel, and a new run is created with it.
#include "run_session.hpp"

namespace standcal::run {

// False (with summary.message) when no run can be opened; nothing was changed then.
bool OpenOrCreateRun(RunSession& session);

}  // namespace standcal::run
