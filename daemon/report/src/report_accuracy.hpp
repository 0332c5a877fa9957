#pragma once
// The report's accuracy section (report.yaml `accuracy:`, the HTML table) of
// an accuracy-driven run: the requirements next to the predicted and the
// achieved guaranteed errors, the choice and the alternatives it rejected.
#include <yaml-cpp/yaml.h>

#include <string>

#include "standcal/report/report.hpp"

namespace standcal::report {

// `accuracy:` into an open map of report.yaml (nothing without data).
void EmitAccuracyReportYaml(YAML::Emitter& e, const ReportData& data);
// The "Accuracy" section of report.html ("" without data).
std::string AccuracyHtml(const ReportData& data);

}  // namespace standcal::report
