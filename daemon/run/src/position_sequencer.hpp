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

// Returns when every position is done or the run must stop (session.stopped).
void MeasureAllPositions(RunSession& session, const RunPlan& run);

// Measures the suspect position of `c` again (up to run.max_attempts
// attempts); its newest passing attempt then replaces the suspect one in the
// estimates — both stay in the store. False when the run must end now
// (stopped, or the position no longer passes: then stopped as inconsistent).
bool RemeasureForConsistency(RunSession& session, const RunPlan& run, const ConsistencyResult& c, int round);

}  // namespace standcal::run
