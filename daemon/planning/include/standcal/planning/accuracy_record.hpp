#pragma once
// The choice of an accuracy-driven run, kept in its run directory
// (accuracy.yaml, written before the first move): a resumed run, `standcal
// report` and `standcal calibration` take σ and the dwell from it, since the
// stored configuration has `accuracy:` instead of `sigma:`.
#include <string>

#include "standcal/common/result.hpp"
#include "standcal/planning/accuracy_choice.hpp"
#include "standcal/settings/daemon_config.hpp"

namespace standcal::planning {

inline constexpr const char* kAccuracyFileName = "accuracy.yaml";

[[nodiscard]] Status WriteAccuracyChoice(const std::string& run_dir, const AccuracyChoice& choice);
// An error naming the file when the run has none or it is unreadable.
Result<AccuracyChoice> LoadAccuracyChoice(const std::string& run_dir);
// σ (plan.sigma), run.dwell_s and the predicted bench time's per-position
// times of the chosen candidate (choice.ok must be true).
void ApplyAccuracyChoice(settings::DaemonConfig& config, const AccuracyChoice& choice);
// For a configuration with `accuracy:` read back from a run's store: applies
// the run directory's choice. An error (with the reason) when the
// configuration has `accuracy:` and the run has no readable choice; nothing
// to do without `accuracy:`.
[[nodiscard]] Status ApplyStoredAccuracyChoice(settings::DaemonConfig& config, const std::string& run_dir);

}  // namespace standcal::planning
