#pragma once
// Accuracy-driven run (`accuracy:`; docs/estimator.md §Accuracy-driven runs):
// before a new run exists and before anything moves, the joint plan for
// every candidate tolerance (through the plan cache), the block's noise at
// the stand's current position (accuracy.characterisation_s, no move), and
// the (tolerance, dwell) that meets every requirement in the least predicted
// bench time. The session then runs with that plan, dwell and σ.
#include "run_session.hpp"

namespace standcal::run {

// True with session.plan, session.config (run.dwell_s, plan.sigma, the
// bench-time per-position times) and session.accuracy set; false with
// summary.message (an unreachable requirement names the parameter and the
// best reachable value). Nothing is stored and nothing moves either way.
bool ChooseRunForAccuracy(RunSession& session);

}  // namespace standcal::run
