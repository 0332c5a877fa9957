#pragma once
// Settle: the encoders must stay inside the deadband for run.settle_time_s
// (stand seconds) within run.settle_timeout_s, else the attempt fails
// (kTimeout) and is re-measured (docs/daemon.md §6.2). kCancelled: an abort
// or a signal arrived.
#include "run_session.hpp"

namespace standcal::run {

Status Settle(RunSession& session, drivers::AnglePair target);

}  // namespace standcal::run
