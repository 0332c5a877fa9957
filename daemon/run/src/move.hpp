#pragma once
// Move: to a planned position with recovery (docs/daemon.md §6.1), and
// stopping the axes, insisted on.
#include "run_session.hpp"

namespace standcal::run {

// The error codes say what a failed move means for the run:
//   kMissedTarget  the stand did not hold the target (stall, creep): this attempt fails;
//   kRefused       the controller refused the move with its own text: this attempt fails;
//   kBusy          the controller stayed busy longer than run.io_recovery_s: this attempt fails;
//   kCancelled     an abort or a signal arrived;
//   kNotConnected  the turntable's link stayed lost longer than run.io_recovery_s (the run
//                  stops, to be continued);
//   kProtocol      a reply the description does not allow (the run fails at once: asking
//                  again or reconnecting cannot make it match);
//   kFatal         an error the description classes fatal (the run fails);
//   kDeviceFault   anything else: the stand cannot be moved (an e-stop — never released by
//                  software —, a fault that will not reset).
// A drive fault is reset and the move re-commanded (twice at most); axes found not
// enabled (a controller that restarted) are enabled again; a link problem
// or a busy controller is retried with back-off (0.2 s doubling to 3 s).
Result<drivers::MoveReport> MoveWithRecovery(RunSession& session, drivers::AnglePair target);

// The stop command, retried with back-off (6 tries, about 3 s) on a fresh
// connection if need be.
Status StopAxes(RunSession& session);

}  // namespace standcal::run
