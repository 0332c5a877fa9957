#pragma once
// After the last position (docs/daemon.md §6.5): estimate, report, and the
// consistency check — an inconsistent run has its suspect position measured
// again and is estimated again, up to run.consistency_remeasure times —
// then the run is completed, or stopped with the reason.
#include "run_session.hpp"
#include "run_state.hpp"

namespace standcal::run {

void Conclude(RunSession& session, const RunPlan& run);

}  // namespace standcal::run
