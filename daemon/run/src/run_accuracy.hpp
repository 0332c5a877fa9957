#pragma once
// Accuracy-driven run (`accuracy:`; docs/estimator.md §Accuracy-driven runs):
// before a new run exists and before anything moves, the joint plan for
// every candidate tolerance (through the plan cache), the block's noise at
// the stand's current position (accuracy.characterisation_s, no move), and
// the (tolerance, dwell) that meets every requirement in the least predicted
// bench time. The session then runs with that plan, dwell and σ.
#include "run_session.hpp"
#include "run_state.hpp"

namespace standcal::run {

// OK with run.plan, run.provenance, run.accuracy and session.config
// (run.dwell_s, plan.sigma, the bench-time per-position times) set; else the
// error says why (an unreachable requirement names the parameter and the best
// reachable value; kInvalidArgument, or the noise characterisation's code).
// Nothing is stored and nothing moves either way.
Status ChooseRunForAccuracy(RunSession& session, RunPlan& run);

}  // namespace standcal::run
