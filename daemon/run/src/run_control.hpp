#pragma once
// The operator's commands (docs/daemon.md §3, §6): taken before every
// attempt. Pause stops the axes and marks the run paused until resume (which
// enables the axes again); `report` rewrites the report from the store now.
// Abort and signals act at once, also in the middle of a step (every wait
// polls RunSession::StopWanted): the attempt in progress is dropped, not
// stored, the axes are stopped and the run is marked aborted (with the
// operator's reason) or, for a signal, left to be continued.
#include "run_session.hpp"
#include "run_state.hpp"

namespace standcal::run {

// An error when the run must end now: SafeStop has run (its error). A report
// written on request sets progress.report_current.
Status HandleCommands(RunSession& session, const RunPlan& run, RunProgress& progress);

}  // namespace standcal::run
