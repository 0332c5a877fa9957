#pragma once
// Store: one attempt in the run store, in one transaction (docs/daemon.md
// §2), passing or failing, with its reasons; then its progress line. The
// report files no longer reflect the store after either (RunProgress).
#include <string>

#include "run_session.hpp"

namespace standcal::run {

// A measured attempt; `raw` is kept when store.store_raw_samples is set.
// `positions`: how many the run has (for the progress line). The error is the
// store's: nothing of the attempt was stored then.
Status StoreAttempt(RunSession& session, const store::PlannedPosition& p, size_t positions, int attempt,
                    const std::string& started_utc, const checks::PositionCheckResult& check,
                    const checks::PositionSeries& raw);
// An attempt that failed before its data could be checked (a miss, no
// settle, a stream that failed): stored with the reason.
Status StoreFailedAttempt(RunSession& session, const store::PlannedPosition& p, size_t positions, int attempt,
                          const std::string& started_utc, const std::string& why);

}  // namespace standcal::run
