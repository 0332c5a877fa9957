#pragma once
// The report's bench-time section (report.yaml `bench_time:`, the HTML
// table): what the plan predicted against what the run took.
#include <yaml-cpp/yaml.h>

#include <string>

#include "standcal/report/report.hpp"

namespace standcal::report {

// `bench_time:` into an open map of report.yaml (nothing without data).
void EmitBenchTimeYaml(YAML::Emitter& e, const ReportData& data);
// The "Bench time" section of report.html ("" without data).
std::string BenchTimeHtml(const ReportData& data);

}  // namespace standcal::report
