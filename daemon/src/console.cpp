#include "console.hpp"

#include <cmath>

namespace standcal::daemon {

void PrintStoredAttempt(RunSession& s, const PlannedPosition& p, int attempt, bool passed,
                        const std::string& first_failure) {
  s.Print("[%3d/%zu] alpha %8.3f beta %8.3f  attempt %d  %s\n", p.index + 1, s.planned.size(), p.alpha_deg,
          p.beta_deg, attempt, passed ? "ok" : ("re-measure: " + first_failure).c_str());
}

void PrintEstimates(RunSession& s, const std::vector<estimator::ParameterEstimate>& estimates,
                    const std::vector<std::pair<std::string, double>>& truth_values, bool coarse_applied,
                    const std::string& report_dir) {
  const bool truth = !truth_values.empty();
  s.Print("\n%-24s %5s %14s %14s %12s %10s%s\n", "parameter", "unit", "estimate", truth ? "true value" : "", "|error|",
          "bound", truth ? "  inside" : "");
  int inside = 0;
  for (const auto& e : estimates) {
    double t = std::nan("");
    for (const auto& [name, value] : truth_values)
      if (name == e.name) t = value;
    const double bound = e.guaranteed_error.value_or(std::nan(""));
    const bool ok = std::abs(e.estimate - t) <= bound;
    inside += ok;
    if (truth)
      s.Print("%-24s %5s %14.6e %14.6e %12.3e %10.3e  %s\n", e.name.c_str(), e.unit.c_str(), e.estimate, t,
              std::abs(e.estimate - t), bound, ok ? "yes" : "NO");
    else
      s.Print("%-24s %5s %14.6e %14s %12s %10.3e\n", e.name.c_str(), e.unit.c_str(), e.estimate, "", "", bound);
  }
  if (truth)
    s.Print("\n%d of %zu estimates lie within their guaranteed bounds of the simulator's truth.\n", inside, estimates.size());
  s.Print("Coarse calibration %s. Report: %s/report.html\n", coarse_applied ? "was applied" : "was not needed",
          report_dir.c_str());
}

}  // namespace standcal::daemon
