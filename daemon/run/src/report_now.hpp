#pragma once
// Report, mid-run: the files rewritten from the store as it is now (the
// control socket's `report`, a run that stops before completing).
#include <string>

#include "run_session.hpp"
#include "run_state.hpp"

namespace standcal::run {

// The report's directory, or "" (a warning says why).
std::string WriteReportNow(RunSession& session, const RunPlan& run);

}  // namespace standcal::run
