// The report's charts, written as plain SVG text: no plotting library, no
// external fonts or scripts, so report.html stays one self-contained file.
#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "report_charts.hpp"
#include "svg_canvas.hpp"

namespace standcal::report::charts {

namespace {

constexpr const char* kGroupColour[3] = {"#1f77b4", "#ff7f0e", "#9467bd"};
constexpr const char* kPass = "#2e9d4f";
constexpr const char* kRemeasured = "#e08a00";
constexpr const char* kFail = "#d62728";
constexpr const char* kGrid = "#e4e4e4";
constexpr const char* kAxis = "#333";

}  // namespace

std::string XmlEscape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        // Control characters are not allowed in XML 1.0 at all.
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n')
          out += ' ';
        else
          out += c;
    }
  }
  return out;
}

std::string FormatNumber(double v, int significant) {
  if (std::isnan(v)) return "\u2014";
  std::string s = fmt::format("{:.{}g}", v, significant);
  if (s[0] == '-') s = "\u2212" + s.substr(1);
  return s;
}

Chart PositionsChart(const ReportData& d) {
  const int width = 900, height = 540;
  const double left = 80, top = 56, size = 420;
  Svg svg(width, height);
  svg.Text(20, 28, "Calibration positions on the (α, β) plane", 16, "start", "#222", "bold");
  auto X = [&](double a) { return left + std::clamp(a, 0.0, 360.0) / 360.0 * size; };
  auto Y = [&](double b) { return top + size - std::clamp(b, 0.0, 360.0) / 360.0 * size; };
  svg.Rect(left, top, size, size, "#fbfbfb", kAxis);
  for (int t = 0; t <= 360; t += 45) {
    if (t > 0 && t < 360) {
      svg.Line(X(t), top, X(t), top + size, kGrid);
      svg.Line(left, Y(t), left + size, Y(t), kGrid);
    }
    svg.Line(X(t), top + size, X(t), top + size + 5, kAxis);
    svg.Line(left - 5, Y(t), left, Y(t), kAxis);
    svg.Text(X(t), top + size + 19, std::to_string(t), 11, "middle");
    svg.Text(left - 9, Y(t) + 4, std::to_string(t), 11, "end");
  }
  svg.Text(left + size / 2, top + size + 42, "α, outer-axis angle (°)", 13, "middle");
  svg.Text(left - 48, top + size / 2, "β, inner-axis angle (°)", 13, "middle", "#222", "normal", -90);

  int n_pass = 0, n_re = 0, n_fail = 0, n_none = 0;
  // Drawing order: not measured, passed, re-measured, failed — problems on top.
  for (int layer = 0; layer < 4; ++layer) {
    for (const ReportPosition& p : d.positions) {
      const int kind = !p.measured ? 0 : !p.passed ? 3 : p.remeasured() ? 2 : 1;
      if (kind != layer) continue;
      const bool have_reached = std::isfinite(p.reached_alpha_deg) && std::isfinite(p.reached_beta_deg);
      const double a = have_reached ? p.reached_alpha_deg : p.planned_alpha_deg;
      const double b = have_reached ? p.reached_beta_deg : p.planned_beta_deg;
      if (!std::isfinite(a) || !std::isfinite(b)) continue;
      switch (kind) {
        case 0:
          svg.Circle(X(a), Y(b), 4.5, "none", "#999", 1.3);
          ++n_none;
          break;
        case 1:
          svg.Circle(X(a), Y(b), 4.5, kPass, "white", 0.8);
          ++n_pass;
          break;
        case 2:
          svg.Circle(X(a), Y(b), 5, kRemeasured, "#222", 1);
          svg.Text(X(a) + 7, Y(b) - 5, std::to_string(p.index), 9, "start", "#7a4b00");
          ++n_re;
          break;
        case 3:
          svg.Cross(X(a), Y(b), 4.5, kFail);
          svg.Text(X(a) + 7, Y(b) - 5, std::to_string(p.index), 9, "start", kFail);
          ++n_fail;
          break;
      }
    }
  }

  // Legend with counts, then the failed positions with their first reason.
  double lx = left + size + 50, ly = top + 10;
  svg.Text(lx, ly, "Check outcome", 13, "start", "#222", "bold");
  ly += 24;
  svg.Circle(lx + 6, ly - 4, 4.5, kPass, "white", 0.8);
  svg.Text(lx + 20, ly, "passed (" + std::to_string(n_pass) + ")", 12);
  ly += 22;
  svg.Circle(lx + 6, ly - 4, 5, kRemeasured, "#222", 1);
  svg.Text(lx + 20, ly, "passed after re-measurement (" + std::to_string(n_re) + ")", 12);
  ly += 22;
  svg.Cross(lx + 6, ly - 4, 4.5, kFail);
  svg.Text(lx + 20, ly, "failed checks (" + std::to_string(n_fail) + ")", 12);
  ly += 22;
  svg.Circle(lx + 6, ly - 4, 4.5, "none", "#999", 1.3);
  svg.Text(lx + 20, ly, "not measured (" + std::to_string(n_none) + ")", 12);
  ly += 18;
  svg.Text(lx, ly, "Markers at the reached angles; labels are plan indices.", 10, "start", "#666");
  ly += 28;
  int listed = 0;
  for (const ReportPosition& p : d.positions) {
    if (!p.measured || p.passed || p.failures.empty()) continue;
    if (listed == 0) {
      svg.Text(lx, ly, "Failed positions", 13, "start", "#222", "bold");
      ly += 20;
    }
    if (listed == 12) {
      svg.Text(lx, ly, "… see report.html for the rest", 10, "start", "#666");
      break;
    }
    std::string reason = p.failures.front();
    if (reason.size() > 58) reason = reason.substr(0, 55) + "…";
    svg.Text(lx, ly,
             "#" + std::to_string(p.index) + " (" + FormatNumber(p.planned_alpha_deg) + "°, " +
                 FormatNumber(p.planned_beta_deg) + "°)",
             11, "start", kFail);
    svg.Text(lx + 12, ly + 14, reason, 10, "start", "#444");
    ly += 32;
    ++listed;
  }
  return svg.Done();
}

Chart ResidualsChart(const ReportData& d) {
  std::vector<const ReportPosition*> rows;
  for (const ReportPosition& p : d.positions)
    if (std::any_of(p.residual.begin(), p.residual.end(), [](double r) { return std::isfinite(r); }))
      rows.push_back(&p);
  const bool in_sigma = d.metadata.sigma && *d.metadata.sigma > 0;
  const double scale = in_sigma ? 1.0 / *d.metadata.sigma : 1e6;  // σ units, or µg (1e-6 ĝ)
  const int width = 900;
  if (rows.empty()) {
    Svg svg(width, 80);
    svg.Text(20, 28, "Residuals per position", 16, "start", "#222", "bold");
    svg.Text(20, 58, "No residuals were computed for this run.", 13, "start", "#666");
    return svg.Done();
  }
  const int height = 360;
  const double left = 80, right = width - 30, top = 62, bottom = height - 62;
  Svg svg(width, height);
  svg.Text(20, 28, "Residuals per position: z − f̄ᵀx̂ for each accelerometer", 16, "start", "#222", "bold");
  double vmax = in_sigma ? 1.2 : 0;
  for (const ReportPosition* p : rows)
    for (double r : p->residual)
      if (std::isfinite(r)) vmax = std::max(vmax, std::abs(r * scale) * 1.1);
  if (!(vmax > 0)) vmax = 1;
  const double step = NiceStep(2 * vmax, 6);
  vmax = std::ceil(vmax / step) * step;
  auto Y = [&](double v) { return top + (vmax - v) / (2 * vmax) * (bottom - top); };
  for (double t = -vmax; t <= vmax + step / 2; t += step) {
    svg.Line(left, Y(t), right, Y(t), std::abs(t) < step / 2 ? kAxis : kGrid);
    svg.Text(left - 8, Y(t) + 4, Tick(t), 11, "end");
  }
  if (in_sigma) {
    svg.Line(left, Y(1), right, Y(1), "#555", 1.2, "6,4");
    svg.Line(left, Y(-1), right, Y(-1), "#555", 1.2, "6,4");
    svg.Text(right - 4, Y(1) - 5, "+σ", 11, "end", "#555");
    svg.Text(right - 4, Y(-1) + 14, "−σ", 11, "end", "#555");
  }
  svg.Text(24, (top + bottom) / 2, in_sigma ? "residual / σ" : "residual (µg = 10⁻⁶ ĝ)", 13, "middle", "#222", "normal",
           -90);
  const double group_w = (right - left) / static_cast<double>(rows.size());
  const double bar_w = std::max(0.8, group_w * 0.8 / 3);
  const std::size_t label_every = std::max<std::size_t>(1, (rows.size() + 29) / 30);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const ReportPosition& p = *rows[i];
    const double x0 = left + i * group_w + group_w * 0.1;
    for (int g = 0; g < 3; ++g) {
      const double r = p.residual[g];
      if (!std::isfinite(r)) continue;
      const double v = r * scale;
      const double y1 = Y(std::max(v, 0.0)), y2 = Y(std::min(v, 0.0));
      svg.Rect(x0 + g * bar_w, y1, bar_w, y2 - y1, kGroupColour[g]);
    }
    if (i % label_every == 0) {
      const double xc = left + (i + 0.5) * group_w;
      svg.Line(xc, bottom, xc, bottom + 4, kAxis);
      svg.Text(xc, bottom + 17, std::to_string(p.index), 10, "middle", p.passed ? "#222" : kFail);
    }
  }
  svg.Line(left, top, left, bottom, kAxis);
  svg.Text((left + right) / 2, bottom + 40, "position (plan index)", 13, "middle");
  double lx = right - 330;
  for (int g = 0; g < 3; ++g) {
    svg.Rect(lx + g * 110, 40, 12, 12, kGroupColour[g]);
    svg.Text(lx + g * 110 + 17, 50, "accelerometer " + std::to_string(g + 1), 11);
  }
  if (in_sigma) svg.Text(left, 50, "dashed: ±σ, the bound on |ρ| the guarantees assume", 11, "start", "#555");
  return svg.Done();
}

Chart EstimatesChart(const ReportData& d) {
  const auto& params = d.parameters;
  const bool any_reference = std::any_of(params.begin(), params.end(), [](const ReportParameter& p) {
    return p.truth.has_value() || p.least_squares_estimate.has_value() || p.aposteriori_estimate.has_value();
  });
  const bool any_truth =
      std::any_of(params.begin(), params.end(), [](const ReportParameter& p) { return p.truth.has_value(); });
  const bool any_ls = std::any_of(params.begin(), params.end(),
                                  [](const ReportParameter& p) { return p.least_squares_estimate.has_value(); });
  const bool any_post = std::any_of(params.begin(), params.end(), [](const ReportParameter& p) {
    return p.aposteriori_estimate.has_value() && p.aposteriori_half_width.has_value();
  });
  const int width = 960;  // room for the longest name (dalpha_minus_alpha_star)
  const double row_h = 26, top = 84;
  const int height = static_cast<int>(top + std::max<std::size_t>(params.size(), 1) * row_h + 96);
  Svg svg(width, height);
  svg.Text(20, 28, "Parameter estimates with their guaranteed error bounds", 16, "start", "#222", "bold");
  if (params.empty()) {
    svg.Text(20, top, "No estimates in this report.", 13, "start", "#666");
    return svg.Done();
  }
  // Columns: names | A: the estimates, scaled per unit | B: the bound, with truth
  // and least squares relative to it | the numbers.
  const double name_right = 160;
  const double a_left = 175, a_right = any_reference ? 445 : 655;
  const double b_left = 480, b_right = 710;
  const double text_left = any_reference ? 727 : 675;
  const double bottom = top + params.size() * row_h;

  // Panel A scale: per unit, the largest |estimate| + bound, so parameters of
  // one kind (angles in rad, scale factors, biases in g) compare by length.
  std::vector<std::pair<std::string, double>> unit_scale;
  auto scale_of = [&](const std::string& unit) -> double& {
    for (auto& u : unit_scale)
      if (u.first == unit) return u.second;
    unit_scale.emplace_back(unit, 0.0);
    return unit_scale.back().second;
  };
  for (const ReportParameter& p : params) {
    double& s = scale_of(p.unit);
    const double err = std::isfinite(p.guaranteed_error) ? p.guaranteed_error : 0;
    if (std::isfinite(p.estimate)) s = std::max(s, std::abs(p.estimate) + err);
    if (p.truth && std::isfinite(*p.truth)) s = std::max(s, std::abs(*p.truth));
  }
  for (auto& u : unit_scale)
    if (!(u.second > 0)) u.second = 1;
  auto AX = [&](double u) { return a_left + (std::clamp(u, -1.08, 1.08) + 1.08) / 2.16 * (a_right - a_left); };

  // Panel B range: ±R guaranteed errors around the estimate, R in [2, 6].
  double R = 2;
  for (const ReportParameter& p : params) {
    if (!(p.guaranteed_error > 0)) continue;
    if (p.truth) R = std::max(R, std::abs(*p.truth - p.estimate) / p.guaranteed_error + 0.6);
    if (p.least_squares_estimate)
      R = std::max(R,
                   (std::abs(*p.least_squares_estimate - p.estimate) + p.least_squares_worst_case_error.value_or(0)) /
                           p.guaranteed_error +
                       0.3);
  }
  R = std::min(std::ceil(R), 6.0);
  auto BX = [&](double u) { return b_left + (std::clamp(u, -R, R) + R) / (2 * R) * (b_right - b_left); };

  svg.Text((a_left + a_right) / 2, top - 34, "estimate (bar) and bound (whiskers)", 12, "middle", "#222", "bold");
  svg.Text((a_left + a_right) / 2, top - 19, "scaled per unit to the largest |value|", 11, "middle", "#555");
  if (any_reference) {
    svg.Text((b_left + b_right) / 2, top - 34, "(value − estimate) / guaranteed error", 12, "middle", "#222", "bold");
    svg.Text((b_left + b_right) / 2, top - 19,
             any_truth ? "green band: the bound; truth must lie in it" : "green band: the guaranteed bound", 11,
             "middle", "#555");
  }
  svg.Text(text_left, top - 19, "estimate ± guaranteed error", 11, "start", "#555", "bold");
  if (any_reference) svg.Rect(BX(-1), top, BX(1) - BX(-1), bottom - top, "#2e9d4f", "none", 0.2);

  for (std::size_t i = 0; i < params.size(); ++i) {
    const ReportParameter& p = params[i];
    const double yc = top + (i + 0.5) * row_h;
    if (i % 2 == 0) svg.Rect(10, top + i * row_h, width - 20, row_h, "#f4f6f8", "none", 0.8);
    svg.Text(name_right, yc + 4, p.name, 12, "end");
    const double err = std::isfinite(p.guaranteed_error) ? p.guaranteed_error : 0;
    const bool violated = p.truth && std::abs(p.estimate - *p.truth) > err;

    // Panel A: a bar from 0 to the estimate, whiskers at estimate ± bound (at
    // least a few pixels apart, so a bound far smaller than the value still shows).
    const double s = scale_of(p.unit);
    if (std::isfinite(p.estimate)) {
      const double x0 = AX(0), x1 = AX(p.estimate / s);
      svg.Rect(std::min(x0, x1), yc - 6, std::abs(x1 - x0), 12, "#9cc3e6", "#1f4e9c");
      const double lo = AX((p.estimate - err) / s), hi = AX((p.estimate + err) / s);
      const double half = std::max((hi - lo) / 2, 2.5);
      svg.Line(x1 - half, yc, x1 + half, yc, "#111", 1.5);
      svg.Line(x1 - half, yc - 8, x1 - half, yc + 8, "#111", 1.5);
      svg.Line(x1 + half, yc - 8, x1 + half, yc + 8, "#111", 1.5);
    }
    if (p.truth) svg.Diamond(AX(*p.truth / s), yc, 4.5, "none", violated ? kFail : "#111");

    // Panel B: everything relative to the estimate, in units of its bound.
    if (any_reference && err > 0 && std::isfinite(p.estimate)) {
      svg.Line(BX(-1), yc, BX(1), yc, "#1f4e9c", 2);
      svg.Line(BX(-1), yc - 5, BX(-1), yc + 5, "#1f4e9c", 1.5);
      svg.Line(BX(1), yc - 5, BX(1), yc + 5, "#1f4e9c", 1.5);
      svg.Circle(BX(0), yc, 3.5, "#1f4e9c");
      if (p.aposteriori_estimate && p.aposteriori_half_width) {
        // The a-posteriori interval: where the data at hand put the truth.
        const double c = (*p.aposteriori_estimate - p.estimate) / err, h = *p.aposteriori_half_width / err;
        svg.Rect(BX(c - h), yc - 9, std::max(BX(c + h) - BX(c - h), 1.0), 5, "#f0a830", "#a0660a", 0.9);
      }
      if (p.least_squares_estimate) {
        const double v = (*p.least_squares_estimate - p.estimate) / err;
        const double e = p.least_squares_worst_case_error.value_or(0) / err;
        svg.Line(BX(v - e), yc + 7, BX(v + e), yc + 7, "#777", 1.3);
        svg.Rect(BX(v) - 3.5, yc + 3.5, 7, 7, "white", "#555");
      }
      if (p.truth) {
        const double v = (*p.truth - p.estimate) / err;
        if (std::abs(v) > R) {
          svg.Triangle(BX(v) + (v > 0 ? -5 : 5), yc - 1, 5, v > 0, kFail);
          svg.Text(BX(v) + (v > 0 ? -12 : 12), yc - 5, FormatNumber(v, 3), 10, v > 0 ? "end" : "start", kFail);
        } else {
          svg.Diamond(BX(v), yc - 1, 5, violated ? kFail : "white", violated ? kFail : "#111");
        }
      }
    }
    std::string text = FormatNumber(p.estimate, 6) + " ± " + FormatNumber(p.guaranteed_error, 3);
    if (!p.unit.empty() && p.unit != "1") text += " " + p.unit;
    svg.Text(text_left, yc + 4, text, 11, "start", violated ? kFail : "#222");
  }

  // Axes after the rows, so the rows' backgrounds do not hide them.
  svg.Line(AX(0), top, AX(0), bottom, "#555", 1);
  for (double t : {-1.0, -0.5, 0.0, 0.5, 1.0}) {
    svg.Line(AX(t), bottom, AX(t), bottom + 4, kAxis);
    svg.Text(AX(t), bottom + 16, Tick(t), 10, "middle");
  }
  svg.Line(a_left, bottom, a_right, bottom, kAxis);
  if (any_reference) {
    svg.Line(BX(0), top, BX(0), bottom, "#777", 1, "3,3");
    for (int t = -static_cast<int>(R); t <= static_cast<int>(R); ++t) {
      svg.Line(BX(t), bottom, BX(t), bottom + 4, kAxis);
      svg.Text(BX(t), bottom + 16, Tick(t), 10, "middle");
    }
    svg.Line(b_left, bottom, b_right, bottom, kAxis);
  }
  // Full scale per unit, then the legend.
  std::string scales = "full scale:";
  for (std::size_t k = 0; k < unit_scale.size(); ++k)
    scales +=
        (k ? ", " : " ") + FormatNumber(unit_scale[k].second, 3) +
        (unit_scale[k].first.empty() || unit_scale[k].first == "1" ? " (dimensionless)" : " " + unit_scale[k].first);
  svg.Text(a_left, bottom + 36, scales, 11, "start", "#444");
  const double ly = bottom + 62;
  svg.Rect(20, ly - 10, 22, 10, "#9cc3e6", "#1f4e9c");
  svg.Text(48, ly, "estimate", 11);
  double lx = 120;
  svg.Line(lx, ly - 5, lx + 16, ly - 5, "#1f4e9c", 2);
  svg.Circle(lx + 8, ly - 5, 3.5, "#1f4e9c");
  svg.Text(lx + 22, ly, "guaranteed bound", 11);
  lx += 140;
  if (any_truth) {
    svg.Diamond(lx + 5, ly - 5, 5, "white", "#111");
    svg.Text(lx + 15, ly, "truth (red: outside the bound)", 11);
    lx += 200;
  }
  if (any_post) {
    svg.Rect(lx, ly - 9, 16, 5, "#f0a830", "#a0660a", 0.9);
    svg.Text(lx + 22, ly, "a-posteriori interval", 11);
    lx += 150;
  }
  if (any_ls) {
    svg.Rect(lx, ly - 9, 7, 7, "white", "#555");
    svg.Line(lx - 8, ly - 5.5, lx + 15, ly - 5.5, "#777", 1.3);
    svg.Text(lx + 22, ly, "least squares and its worst-case error", 11);
  }
  return svg.Done();
}

}  // namespace standcal::report::charts
