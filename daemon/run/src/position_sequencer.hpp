#pragma once
// The order of attempts (docs/daemon.md §6.4): every planned position in the
// stored order, up to run.max_attempts attempts each; with
// run.remeasure_failed_at_end a second round for the positions that failed;
// run.max_consecutive_failed failed positions in a row stop the run; and the
// consistency re-measure of one suspect position after estimation.
#include "run_session.hpp"
#include "run_state.hpp"
#include "standcal/run/run_estimation.hpp"

namespace standcal::run {

// OK when every position is done (progress.summary counts them); an error
// when the run must stop: SafeStop has run (its error).
Status MeasureAllPositions(RunSession& session, const RunPlan& run, RunProgress& progress);

// Measures the suspect position of `c` again (up to run.max_attempts
// attempts); its newest passing attempt then replaces the suspect one in the
// estimates — both stay in the store (the position joins
// progress.remeasured_for_consistency). An error when the run must end now:
// SafeStop has run (stopped, or the position no longer passes: then stopped
// as inconsistent).
Status RemeasureForConsistency(RunSession& session, const RunPlan& run, RunProgress& progress,
                               const ConsistencyResult& c, int round);

}  // namespace standcal::run
