#pragma once
// Report, mid-run: the files rewritten from the store as it is now (the
// control socket's `report`, a run that stops before completing).
#include <set>
#include <string>

#include "run_session.hpp"
#include "run_state.hpp"

namespace standcal::run {

// The report's directory; the error ("report: …") says why none was written.
// `remeasured_for_consistency`: RunProgress's.
Result<std::string> WriteReportNow(RunSession& session, const RunPlan& run,
                                   const std::set<int>& remeasured_for_consistency);

}  // namespace standcal::run
