#pragma once
// calibration.yaml: the versioned file a block's calibration is delivered in
// (schema `standcal-calibration/1`, docs/calibration.md §1). The writer puts
// the formula to apply it in the file's header comment; the loader validates
// everything and refuses files of another schema version. Neither throws.
#include <string>

#include "standcal/calibration/calibration.hpp"

namespace standcal::calibration {

// The file's text: header comment, metadata, the block's model with every
// guaranteed error (and a-posteriori interval where there is one), the
// recorded stand and mounting parameters, the compensation b and C_s for all
// eight sign patterns, and what the calibration does not determine. Numbers
// have 17 significant digits (a round trip is exact).
std::string CalibrationYaml(const Calibration& c);

// Writes CalibrationYaml to `path` via a temporary file, fsync and rename (a
// reader never sees half a file; an earlier file survives a failed write).
// Returns "" or the error.
[[nodiscard]] std::string WriteCalibrationFile(const Calibration& c, const std::string& path);

// Parses and validates a calibration file's text; `file` names it in messages.
// Errors name the file, the key path and what is allowed, e.g.
//   cal.yaml: key 'schema': 'standcal-calibration/2' is not a schema this software
//   reads; allowed: standcal-calibration/1
// Besides types and ranges, the loader checks that the compensation matrices
// and b are those the block's parameters give (a hand-edited number in one
// place but not the other is refused).
[[nodiscard]] CalibrationResult ParseCalibration(const std::string& text, const std::string& file);
[[nodiscard]] CalibrationResult LoadCalibrationFile(const std::string& path);

}  // namespace standcal::calibration
