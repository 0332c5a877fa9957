// libFuzzer target: the calibration file loader (calibration.yaml,
// docs/calibration.md).
//
// Random text goes through calibration::ParseCalibration, which must never
// throw: every refusal is a message naming the file. A file it accepts must
// survive write → parse unchanged (the writer's text is a file the loader
// reads back to the same numbers), and its compensation must be the inverse
// of its model matrix for every sign pattern.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "standcal/calibration/calibration_file.hpp"

namespace {

#define CHECK(cond)                \
  do {                             \
    if (!(cond)) __builtin_trap(); \
  } while (0)

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace standcal::calibration;
  const std::string text(reinterpret_cast<const char*>(data), size);
  CalibrationResult r;
  try {
    r = ParseCalibration(text, "fuzz.yaml");
  } catch (...) {
    std::fprintf(stderr, "ParseCalibration threw\n");
    std::abort();
  }
  if (!r.ok()) {
    CHECK(r.error.rfind("fuzz.yaml", 0) == 0);
    return 0;
  }
  const Calibration& c = *r.calibration;
  const CalibrationResult again = ParseCalibration(CalibrationYaml(c), "again.yaml");
  CHECK(again.ok());
  CHECK(again.calibration->parameters.size() == c.parameters.size());
  for (std::size_t i = 0; i < c.parameters.size(); ++i) {
    CHECK(again.calibration->parameters[i].estimate == c.parameters[i].estimate);
    CHECK(again.calibration->parameters[i].guaranteed_error == c.parameters[i].guaranteed_error);
  }
  for (SignPattern s = 0; s < kSignPatterns; ++s) {
    CHECK(again.calibration->compensation[s] == c.compensation[s]);
    const double residual = (c.compensation[s] * c.block.Matrix(s) - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    CHECK(residual < 1e-6);
  }
  return 0;
}
