#pragma once
// `verify:` — verification positions after the plan's, which check the
// calibration (docs/calibration.md §8; standcal/run/verification.hpp).
#include "standcal/config/section.hpp"

namespace standcal::settings {

// `verify:` of the run configuration.
struct VerifyOptions {
  int positions = 0;  // 0: no verification
  static constexpr int kMaxPositions = 64;
  static VerifyOptions FromYaml(const config::Section& verify);
};

}  // namespace standcal::settings
