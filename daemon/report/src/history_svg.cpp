// The block history's figure: every registered parameter over time, one panel
// each, estimate with its guaranteed bound (whiskers) and a-posteriori
// interval (bar) per run; runs flagged for that parameter in red. Same style
// and canvas as the report's charts (svg_canvas.hpp).
#include <time.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "standcal/report/block_history.hpp"
#include "svg_canvas.hpp"

namespace standcal::report {

namespace {

using charts::FormatNumber;
using charts::NiceStep;
using charts::Svg;
using charts::Tick;

constexpr const char* kAxis = "#333";
constexpr const char* kGrid = "#e4e4e4";
constexpr const char* kPoint = "#1f4e9c";
constexpr const char* kFlag = "#d62728";

// Seconds since the epoch of an ISO 8601 UTC time (2024-05-01T10:15:30[.123]Z), or NaN.
double EpochSeconds(const std::string& iso) {
  std::tm tm{};
  int fraction_ms = 0;
  if (std::sscanf(iso.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour, &tm.tm_min,
                  &tm.tm_sec) != 6)
    return NAN;
  if (iso.size() > 20 && iso[19] == '.') std::sscanf(iso.c_str() + 20, "%3d", &fraction_ms);
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return static_cast<double>(timegm(&tm)) + fraction_ms / 1000.0;
}

const calibration::ParameterValue* Find(const store::RegisteredRun& r, const std::string& name) {
  for (const auto& p : r.parameters)
    if (p.name == name) return &p;
  return nullptr;
}

}  // namespace

std::string HistorySvg(const BlockHistory& h) {
  // Every parameter name any run registered, in the estimator's order first.
  std::vector<std::string> names;
  for (const auto& s : calibration::ParameterSpecs())
    for (const HistoryRow& row : h.rows)
      if (Find(row.run, s.name)) {
        names.push_back(s.name);
        break;
      }
  for (const HistoryRow& row : h.rows)
    for (const auto& p : row.run.parameters)
      if (std::find(names.begin(), names.end(), p.name) == names.end()) names.push_back(p.name);
  // (run index, parameter) pairs that disagree with some other run.
  std::set<std::pair<std::size_t, std::string>> flagged;
  for (std::size_t i = 0; i < h.rows.size(); ++i)
    for (const RunDisagreement& d : h.rows[i].disagreements)
      for (const ParameterDisagreement& p : d.parameters) {
        flagged.insert({i, p.name});
        flagged.insert({static_cast<std::size_t>(d.earlier), p.name});
      }

  // The x axis: the runs' finish times if all parse and differ, else their order.
  std::vector<double> t;
  bool by_time = h.rows.size() > 1;
  for (const HistoryRow& row : h.rows) {
    t.push_back(EpochSeconds(row.run.run_finished_utc));
    by_time = by_time && std::isfinite(t.back());
  }
  double t0 = 0, t1 = 1;
  if (by_time) {
    t0 = *std::min_element(t.begin(), t.end());
    t1 = *std::max_element(t.begin(), t.end());
    by_time = t1 > t0;
  }
  if (!by_time) {
    for (std::size_t i = 0; i < t.size(); ++i) t[i] = static_cast<double>(i);
    t0 = 0;
    t1 = std::max<double>(1, static_cast<double>(t.size()) - 1);
  }

  const int columns = 3, panel_w = 330, panel_h = 190;
  const int rows = std::max(1, static_cast<int>((names.size() + columns - 1) / columns));
  const int top = 92;
  Svg svg(columns * panel_w + 20, top + rows * panel_h + 40);
  svg.Text(20, 28, "Block " + h.block_serial + ": calibrations over time", 16, "start", "#222", "bold");
  svg.Text(20, 46,
           std::to_string(h.rows.size()) +
               " registered runs; points: estimates, whiskers: guaranteed error, "
               "bars: a-posteriori interval",
           11, "start", "#555");
  svg.Text(20, 60,
           "red: differs from another run by more than the sum of both bounds (" + std::string(kDisagreementMeaning) +
               "); only the block's parameters are compared",
           11, "start", kFlag);
  svg.Text(20, 74,
           by_time ? "x: run finish time, " + h.rows.front().run.run_finished_utc.substr(0, 16) + " to " +
                         h.rows.back().run.run_finished_utc.substr(0, 16) + " UTC; labels: run number (as in the table)"
                   : "x: run number (as in the table)",
           11, "start", "#555");
  if (h.rows.empty()) {
    svg.Text(20, top + 20, "No registered runs.", 13, "start", "#666");
    return svg.Done().svg;
  }

  for (std::size_t k = 0; k < names.size(); ++k) {
    const std::string& name = names[k];
    const double px = 10 + static_cast<double>(k % columns) * panel_w;
    const double py = top + static_cast<double>(k / columns) * panel_h;
    const double left = px + 62, right = px + panel_w - 14, ptop = py + 24, bottom = py + panel_h - 34;
    std::string unit;
    double lo = INFINITY, hi = -INFINITY;
    for (const HistoryRow& row : h.rows) {
      const auto* p = Find(row.run, name);
      if (!p || !std::isfinite(p->estimate)) continue;
      unit = p->unit;
      const double e = std::isfinite(p->guaranteed_error) ? p->guaranteed_error : 0;
      lo = std::min(lo, p->estimate - e);
      hi = std::max(hi, p->estimate + e);
      if (p->a_posteriori) {
        lo = std::min(lo, p->a_posteriori->estimate - p->a_posteriori->half_width);
        hi = std::max(hi, p->a_posteriori->estimate + p->a_posteriori->half_width);
      }
    }
    svg.Text(px + 10, py + 14, name + (unit.empty() || unit == "1" ? "" : " (" + unit + ")"), 12, "start", "#222",
             "bold");
    if (!(hi >= lo)) continue;
    if (hi == lo) {
      lo -= std::max(std::abs(lo) * 0.1, 1e-9);
      hi += std::max(std::abs(hi) * 0.1, 1e-9);
    }
    const double pad = (hi - lo) * 0.08;
    lo -= pad;
    hi += pad;
    const double step = NiceStep(hi - lo, 4);
    auto Y = [&](double v) { return bottom - (v - lo) / (hi - lo) * (bottom - ptop); };
    auto X = [&](double x) { return left + 8 + (x - t0) / (t1 - t0) * (right - left - 16); };
    svg.Rect(left, ptop, right - left, bottom - ptop, "#fbfbfb", kAxis);
    for (double v = std::ceil(lo / step) * step; v <= hi; v += step) {
      svg.Line(left, Y(v), right, Y(v), kGrid);
      svg.Text(left - 5, Y(v) + 4, Tick(v), 10, "end");
    }
    const std::size_t label_every = std::max<std::size_t>(1, (h.rows.size() + 11) / 12);
    for (std::size_t i = 0; i < h.rows.size(); ++i) {
      const auto* p = Find(h.rows[i].run, name);
      if (!p || !std::isfinite(p->estimate)) continue;
      const bool red = flagged.count({i, name}) > 0;
      const char* colour = red ? kFlag : kPoint;
      const double x = X(t[i]);
      if (p->a_posteriori)
        svg.Rect(x - 4, Y(p->a_posteriori->estimate + p->a_posteriori->half_width), 8,
                 Y(p->a_posteriori->estimate - p->a_posteriori->half_width) -
                     Y(p->a_posteriori->estimate + p->a_posteriori->half_width),
                 colour, "none", 0.25);
      if (std::isfinite(p->guaranteed_error)) {
        const double y1 = Y(p->estimate + p->guaranteed_error), y2 = Y(p->estimate - p->guaranteed_error);
        svg.Line(x, y1, x, y2, colour, 1.4);
        svg.Line(x - 4, y1, x + 4, y1, colour, 1.4);
        svg.Line(x - 4, y2, x + 4, y2, colour, 1.4);
      }
      svg.Circle(x, Y(p->estimate), 3.2, colour);
      if (i % label_every == 0 || red)
        svg.Text(x, bottom + 14, std::to_string(i + 1), 9, "middle", red ? kFlag : "#444");
    }
    const auto* last = Find(h.rows.back().run, name);
    if (last)
      svg.Text(right, bottom + 28,
               "last: " + FormatNumber(last->estimate, 4) + " ± " + FormatNumber(last->guaranteed_error, 2), 10, "end",
               "#444");
  }
  return svg.Done().svg;
}

}  // namespace standcal::report
