#pragma once
// Plan: the run's positions and its store (docs/daemon.md §6, "Resume"). An
// unfinished run in the data directory is continued with its own plan.yaml
// and stored order; otherwise the plan is computed (or read from
// run.plan_file), ordered for short travel, and a new run is created with it.
#include "run_session.hpp"
#include "run_state.hpp"

namespace standcal::run {

// Fills `run` (the plan, its provenance and accuracy choice, the stored
// positions, the run's id and directory) and opens the session's store. An
// error says why no run can be opened; nothing was changed then. On an error
// `run` keeps what was read before it (a resumed run's plan): the run's end
// reports the store, if it was opened, with it. The error codes: kIo (the
// data directory is not writable), kInvalidArgument (no plan: it cannot be
// computed or read, an accuracy requirement no run can meet), or the store's.
Status OpenOrCreateRun(RunSession& session, RunPlan& run);

}  // namespace standcal::run
