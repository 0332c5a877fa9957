#pragma once
// Helpers of the calibration tests: a plausible calibration input (the 18
// parameters with their bounds).
#include <string>

#include "daemon_test_util.hpp"  // TempDir (header only, no daemon code)
#include "standcal/calibration/calibration.hpp"

namespace calibration_test {

using standcal::daemon::testing::TempDir;

inline standcal::calibration::CalibrationInput SampleInput(const std::string& convention = "A1") {
  standcal::calibration::CalibrationInput in;
  auto& m = in.metadata;
  m.block_serial = "BLK-0042";
  m.stand = "stand #2";
  m.run_id = "20240501T101530Z-3fa2";
  m.run_started_utc = "2024-05-01T10:15:30.000Z";
  m.run_finished_utc = "2024-05-01T12:15:30.000Z";
  m.written_utc = "2024-05-01T12:16:00.000Z";
  m.software_version = "0.1.0";
  m.config_hash = "0123456789abcdef";
  m.convention = convention;
  m.sigma = 2e-5;
  m.g_model = 9.81;
  m.g_model_source = "run.g_model of the run's configuration";
  m.reading_unit = "m/s2";
  m.counts_scale = 1e-6;
  int k = 0;
  for (const auto& spec : standcal::calibration::ParameterSpecs()) {
    standcal::calibration::ParameterValue p;
    p.name = spec.name;
    p.unit = spec.unit;
    // Distinct values of the usual size (1e-3), 1/3 so that all 17 digits matter.
    p.estimate = (k % 2 ? -1.0 : 1.0) * (1.0 + k / 3.0) * 1e-4;
    p.guaranteed_error = (2.0 + k / 7.0) * 1e-5;
    if (k % 3 == 0) p.a_posteriori = standcal::calibration::Interval{p.estimate + 1e-6 / 3.0, 1e-5 / 3.0};
    in.parameters.push_back(p);
    ++k;
  }
  return in;
}

}  // namespace calibration_test
