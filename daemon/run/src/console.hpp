#pragma once
// What a foreground run prints: one line per stored attempt (the fault
// campaign reads these: "[ i/N] alpha … attempt k  …" is printed only after
// the attempt's transaction committed) and the final table of estimates.
#include <string>
#include <utility>
#include <vector>

#include "run_session.hpp"

namespace standcal::run {

// `positions`: how many the run has.
void PrintStoredAttempt(RunSession& session, const store::PlannedPosition& p, size_t positions, int attempt,
                        bool passed, const std::string& first_failure);
// The estimates with their bounds and a-posteriori intervals (and the
// simulator's truth when there is one), then σ_min/σ and the fine stage.
void PrintEstimates(RunSession& session, const estimator::EstimationResult& result,
                    const std::vector<std::pair<std::string, double>>& truth, const std::string& report_dir);
// The verification block: each verification position's |residual| against its bound, and the verdict.
void PrintVerification(RunSession& session, const VerificationResult& verification);

}  // namespace standcal::run
