// The plan figure (admissible.svg, `standcal plan`): see plan_figure.hpp.
#include "standcal/report/plan_figure.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace standcal::report {

namespace {
const char* kGroupColour[3] = {"#4c78a8", "#59a14f", "#e15759"};
}

std::string AdmissibleFigureSvg(const estimator::AdmissibleSet& set, const estimator::Plan& plan) {
  const auto& grid = set.grid;
  const int na = grid.alpha.Count(), nb = grid.beta.Count();
  const double a0 = grid.alpha.start_deg, a1 = grid.alpha.Value(na - 1);
  const double b0 = grid.beta.start_deg, b1 = grid.beta.Value(nb - 1);
  const double panel = 300, margin_left = 55, margin_top = 70, gap = 70, margin_bottom = 95;
  const double width = margin_left + 3 * panel + 2 * gap + 20;
  const double height = margin_top + panel + margin_bottom;
  const double span_a = std::max(a1 - a0 + grid.alpha.step_deg, 1e-9);
  const double span_b = std::max(b1 - b0 + grid.beta.step_deg, 1e-9);
  auto x_of = [&](int g, double a) { return margin_left + g * (panel + gap) + (a - a0) / span_a * panel; };
  auto y_of = [&](double b) { return margin_top + panel - (b - b0) / span_b * panel; };
  const double cell_w = grid.alpha.step_deg / span_a * panel, cell_h = grid.beta.step_deg / span_b * panel;

  std::ostringstream s;
  s.precision(6);
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << width << "' height='" << height << "' viewBox='0 0 "
    << width << " " << height << "' font-family='sans-serif' font-size='12'>\n"
    << "<rect width='100%' height='100%' fill='white'/>\n"
    << "<text x='" << width / 2 << "' y='22' text-anchor='middle' font-size='16' font-weight='bold'>"
    << "Admissible positions per accelerometer and the optimal plan (convention "
    << estimator::ToString(plan.options.convention) << ", " << plan.positions.size() << " positions)</text>\n"
    << "<text x='" << width / 2 << "' y='42' text-anchor='middle' fill='#444'>Shaded: the sign of "
    << "that accelerometer's input is guaranteed (|M_p| &gt; s_p). Filled dots: positions where the "
    << "plan uses this accelerometer; open circles: other plan positions.</text>\n";

  for (int g = 0; g < 3; ++g) {
    const double px = margin_left + g * (panel + gap);
    s << "<g>\n<rect x='" << px << "' y='" << margin_top << "' width='" << panel << "' height='" << panel
      << "' fill='#f4f4f4' stroke='#333'/>\n";
    // Run-length encode each α column's admissible β runs: thousands of rects
    // instead of one per grid point.
    std::vector<std::vector<char>> admissible(na, std::vector<char>(nb, 0));
    for (const auto& c : set.candidates)
      if (c.group == g) admissible[c.alpha_index][c.beta_index] = 1;
    s << "<g fill='" << kGroupColour[g] << "' fill-opacity='0.35' shape-rendering='crispEdges'>";
    for (int i = 0; i < na; ++i)
      for (int k = 0; k < nb;) {
        if (!admissible[i][k]) {
          ++k;
          continue;
        }
        int end = k;
        while (end + 1 < nb && admissible[i][end + 1]) ++end;
        const double x = x_of(g, grid.alpha.Value(i) - grid.alpha.step_deg / 2);
        const double y = y_of(grid.beta.Value(end) + grid.beta.step_deg / 2);
        s << "<rect x='" << x << "' y='" << y << "' width='" << cell_w + 0.05 << "' height='"
          << (end - k + 1) * cell_h + 0.05 << "'/>";
        k = end + 1;
      }
    s << "</g>\n";
    for (const auto& p : plan.positions) {
      const bool used = std::find(p.groups.begin(), p.groups.end(), g) != p.groups.end();
      s << "<circle cx='" << x_of(g, p.alpha_deg) << "' cy='" << y_of(p.beta_deg) << "' r='" << (used ? 3.5 : 2.5)
        << "' fill='" << (used ? "#000" : "none") << "' stroke='#000'"
        << " stroke-width='" << (used ? 0.5 : 0.8) << "'><title>alpha " << p.alpha_deg << "°, beta " << p.beta_deg
        << "°</title></circle>\n";
    }
    // Axes: ticks every 90° (or the range ends).
    for (double t : {0.0, 90.0, 180.0, 270.0, 360.0}) {
      if (t >= a0 - 1e-9 && t <= a1 + 1e-9)
        s << "<text x='" << x_of(g, t) << "' y='" << margin_top + panel + 16 << "' text-anchor='middle'>" << t
          << "</text>";
      if (t >= b0 - 1e-9 && t <= b1 + 1e-9)
        s << "<text x='" << px - 6 << "' y='" << y_of(t) + 4 << "' text-anchor='end'>" << t << "</text>";
    }
    long used_here = 0;
    for (const auto& p : plan.positions) used_here += std::count(p.groups.begin(), p.groups.end(), g);
    s << "\n<text x='" << px + panel / 2 << "' y='" << margin_top - 10
      << "' text-anchor='middle' font-weight='bold' fill='" << kGroupColour[g] << "'>Accelerometer " << g + 1
      << " (group " << g + 1 << ")</text>\n"
      << "<text x='" << px + panel / 2 << "' y='" << margin_top + panel + 34
      << "' text-anchor='middle'>outer angle α, degrees</text>\n"
      << "<text transform='translate(" << px - 36 << "," << margin_top + panel / 2
      << ") rotate(-90)' text-anchor='middle'>inner angle β, degrees</text>\n"
      << "<text x='" << px + panel / 2 << "' y='" << margin_top + panel + 54 << "' text-anchor='middle' fill='#444'>"
      << set.per_group[g] << " admissible points; used at " << used_here << " plan positions</text>\n</g>\n";
  }
  s << "</svg>\n";
  return s.str();
}

}  // namespace standcal::report
