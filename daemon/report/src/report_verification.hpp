#pragma once
// The report's verification section (report.yaml `verification:`, the HTML
// table): the calibration applied at the verification positions against the
// stand's specific force there (docs/calibration.md §8).
#include <yaml-cpp/yaml.h>

#include <string>

#include "standcal/report/report.hpp"

namespace standcal::report {

// `verification:` into an open map of report.yaml (nothing without data).
void EmitVerificationYaml(YAML::Emitter& e, const ReportData& data);
// The "Verification" section of report.html ("" without data).
std::string VerificationHtml(const ReportData& data);

}  // namespace standcal::report
