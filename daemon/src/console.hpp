#pragma once
// What a foreground run prints: one line per stored attempt (the fault
// campaign reads these: "[ i/N] alpha … attempt k  …" is printed only after
// the attempt's transaction committed) and the final table of estimates.
#include <string>
#include <utility>
#include <vector>

#include "run_session.hpp"

namespace standcal::daemon {

void PrintStoredAttempt(RunSession& session, const PlannedPosition& p, int attempt, bool passed,
                        const std::string& first_failure);
void PrintEstimates(RunSession& session, const std::vector<estimator::ParameterEstimate>& estimates,
                    const std::vector<std::pair<std::string, double>>& truth, bool coarse_applied,
                    const std::string& report_dir);

}  // namespace standcal::daemon
