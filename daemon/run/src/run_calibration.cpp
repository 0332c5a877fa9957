#include "standcal/run/run_calibration.hpp"

#include <cmath>
#include <filesystem>

#include "standcal/calibration/calibration_file.hpp"
#include "standcal/version.hpp"

namespace standcal::run {

namespace fs = std::filesystem;

calibration::CalibrationInput CalibrationInputForRun(const settings::DaemonConfig& config,
                                                     const store::RunMetadata& meta,
                                                     const std::vector<estimator::ParameterEstimate>& estimates) {
  calibration::CalibrationInput in;
  calibration::CalibrationMetadata& m = in.metadata;
  m.block_serial = meta.block_serial;
  m.stand = meta.stand;
  m.run_id = meta.run_id;
  m.run_started_utc = meta.created_utc;
  m.run_finished_utc = meta.updated_utc;
  m.software_version = standcal::kVersion;  // the software that computed these estimates
  m.config_hash = meta.config_hash;
  m.convention = estimator::ToString(config.plan.convention);
  m.sigma = config.plan.sigma;
  m.g_model = config.run.g_model;
  m.g_model_source = "run.g_model of the run's configuration";
  m.reading_unit = drivers::ToString(config.block.unit);
  // Readings are counts × block.scale in block.unit (docs/protocols.md); in
  // counts the scale is 1.
  m.counts_scale = config.block.unit == drivers::BlockUnit::kCounts ? 1.0 : config.block.scale;
  for (const estimator::ParameterEstimate& e : estimates) {
    calibration::ParameterValue p;
    p.name = e.name;
    p.unit = e.unit;
    p.estimate = e.estimate;
    p.guaranteed_error = e.guaranteed_error.value_or(std::nan(""));
    if (e.a_posteriori) p.a_posteriori = calibration::Interval{e.a_posteriori->estimate, e.a_posteriori->half_width};
    in.parameters.push_back(std::move(p));
  }
  return in;
}

Result<RunCalibrationOutcome> WriteRunCalibration(const settings::DaemonConfig& config, const store::RunMetadata& meta,
                                                  const std::vector<estimator::ParameterEstimate>& estimates,
                                                  const std::string& run_dir, const std::string& data_dir) {
  const calibration::CalibrationResult built =
      calibration::BuildCalibration(CalibrationInputForRun(config, meta, estimates));
  if (!built.ok())
    return MakeError(Error::Code::kInvalidArgument, "run " + meta.run_id + ": no calibration: " + built.error);
  calibration::Calibration c = *built.calibration;
  c.metadata.written_utc = store::UtcNowIso8601();
  RunCalibrationOutcome out;
  out.file = (fs::path(run_dir) / kCalibrationFileName).string();
  if (std::string why = calibration::WriteCalibrationFile(c, out.file); !why.empty())
    return MakeError(Error::Code::kIo, why);
  Result<store::BlockRegistry> registry = store::BlockRegistry::Open(data_dir, store::BlockRegistry::Mode::kReadWrite);
  if (!registry) return registry.error();
  out.registry_file = registry->file();
  Result<store::RegisterOutcome> r =
      registry->Register(store::RegisteredRunFromCalibration(c, calibration::CalibrationYaml(c)));
  if (!r) return r.error();
  out.registered = *r;
  return out;
}

}  // namespace standcal::run
