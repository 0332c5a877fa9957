// The run directory's accuracy.yaml: see accuracy_record.hpp.
#include "standcal/planning/accuracy_record.hpp"

#include <filesystem>

#include "standcal/common/atomic_file.hpp"
#include "standcal/planning/bench_time.hpp"

namespace standcal::planning {

namespace fs = std::filesystem;

Status WriteAccuracyChoice(const std::string& run_dir, const AccuracyChoice& choice) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  EmitAccuracyYaml(e, choice);
  return WriteFileAtomically(fs::path(run_dir) / kAccuracyFileName,
                             "# The choice of this accuracy-driven run (docs/estimator.md §Accuracy-driven runs)\n" +
                                 std::string(e.c_str()) + "\n");
}

Result<AccuracyChoice> LoadAccuracyChoice(const std::string& run_dir) {
  const std::string file = (fs::path(run_dir) / kAccuracyFileName).string();
  std::error_code ec;
  if (!fs::exists(file, ec)) return MakeError(Error::Code::kIo, file + " does not exist");
  try {
    return AccuracyChoiceFromYaml(YAML::LoadFile(file));
  } catch (const std::exception& e) {
    return MakeError(Error::Code::kIo, file + " is unreadable: " + e.what());
  }
}

void ApplyAccuracyChoice(settings::DaemonConfig& config, const AccuracyChoice& choice) {
  const AccuracyCandidate* c = choice.Chosen();
  if (!c) return;
  config.run.dwell_s = c->dwell_s;
  config.plan.sigma = c->sigma;
  config.plan.motion = settings::RunMotion(config.plan.motion, config.run);
}

Status ApplyStoredAccuracyChoice(settings::DaemonConfig& config, const std::string& run_dir) {
  if (!config.accuracy) return OkStatus();
  Result<AccuracyChoice> choice = LoadAccuracyChoice(run_dir);
  if (!choice.ok())
    return MakeError(Error::Code::kIo, "the run's configuration has accuracy: but " + choice.error().message);
  if (!choice->Chosen())
    return MakeError(Error::Code::kInvalidArgument, "the run's " + std::string(kAccuracyFileName) + " holds no choice");
  ApplyAccuracyChoice(config, *choice);
  return OkStatus();
}

}  // namespace standcal::planning
