#include "standcal/run/stored_run.hpp"

#include "standcal/report/simulated_truth.hpp"

#include <filesystem>

#include "standcal/config/section.hpp"
#include "standcal/planning/accuracy_record.hpp"

namespace standcal::run {

Result<StoredRunEstimate> EstimateStoredRun(const store::RunStore& store, const store::RunMetadata& meta,
                                            const std::string& run_dir) {
  StoredRunEstimate out;
  try {
    out.config = settings::ParseDaemonConfig(meta.config_text, run_dir + " (configuration stored with the run)");
    // An accuracy-driven run's σ and dwell are in its accuracy.yaml.
    if (Status st = planning::ApplyStoredAccuracyChoice(out.config, run_dir); !st.ok()) return st.error();
    out.plan = estimator::PlanFromYaml(
        config::Section::LoadFile((std::filesystem::path(run_dir) / "plan.yaml").string()), out.config.plan);
  } catch (const config::ConfigError& e) {
    return MakeError(Error::Code::kInvalidArgument, e.what());
  }
  auto planned = store.Plan();
  if (!planned.ok()) return planned.error();
  auto completed = store.CompletedPositions();
  if (!completed.ok()) return completed.error();
  out.estimation = EstimateRun(out.config, out.plan, completed.value(), planned->size());
  out.report = BuildReport(out.config, store, out.plan, out.estimation, report::SimulatedTruth(out.config, run_dir));
  return out;
}

}  // namespace standcal::run
