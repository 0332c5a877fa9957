#pragma once
// After the last position (docs/daemon.md §6.5): estimate, report, and the
// consistency check — an inconsistent run has its suspect position measured
// again and is estimated again, up to run.consistency_remeasure times —
// then the run is completed, or stopped with the reason.
#include "run_session.hpp"
#include "run_state.hpp"

namespace standcal::run {

// OK: the run completed (progress.summary says so, with the report's
// directory). An error: the run was stopped (SafeStop has run: its error),
// its report written with the store's state. Reads and updates
// progress.remeasured_for_consistency, progress.report_current.
Status Conclude(RunSession& session, const RunPlan& run, RunProgress& progress);

}  // namespace standcal::run
