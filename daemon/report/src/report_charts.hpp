#pragma once
// Internal: the report's charts as standalone <svg> elements, shared by
// report.svg (stacked) and report.html (inline, one per section).
#include <string>
#include <string_view>

#include "standcal/report/report.hpp"

namespace standcal::report::charts {

struct Chart {
  std::string svg;  // a complete <svg …>…</svg> element with width/height set
  int width = 0;
  int height = 0;
};

// Positions on the (α, β) plane, 0–360° both axes, marked by check outcome.
Chart PositionsChart(const ReportData& data);
// Per-position residuals of the three groups (bars), in σ units when σ is known.
Chart ResidualsChart(const ReportData& data);
// Estimates with their guaranteed bounds, each row normalised; plus, when a
// truth is known, (estimate − truth) / guaranteed error.
Chart EstimatesChart(const ReportData& data);

std::string XmlEscape(std::string_view s);
// %.Ng formatting; NaN as "—".
std::string FormatNumber(double v, int significant = 4);

}  // namespace standcal::report::charts
