#pragma once
// One attempt at one position: move → settle → block settle → acquire →
// check → store. Each step is its own file (move, settle, block_settle,
// acquire, dwell_checks, store_attempt); this one only runs them in order
// and decides, from the error code a step returns, what a failure means:
//   kCancelled     an abort or a signal: the attempt is dropped, the run ends as asked;
//   kNotConnected  a link or port lost longer than run.io_recovery_s: the run stops, to be continued;
//   kDeviceFault   the stand cannot go on (e-stop, a fault that stays): the run stops, failed;
//   kProtocol      a controller reply the description does not allow: the run stops, failed;
//   kFatal         a controller error of class fatal: the run stops, failed;
//   anything else  this attempt failed (a refused move, a miss, ...): it is stored with the
//                  reason and measured again.
#include "run_session.hpp"
#include "run_state.hpp"

namespace standcal::run {

// True: the attempt passed; false: it failed and is stored with its reasons
// (to be measured again). An error: the run stops — SafeStop has run (its
// error; progress.summary says why) and the attempt is not stored.
// `positions`: how many the run has (for the messages). The attempt's phases
// go to progress.bench.
Result<bool> MeasureOnce(RunSession& session, RunProgress& progress, const store::PlannedPosition& p, size_t positions,
                         int attempt);

}  // namespace standcal::run
