#include "console.hpp"

#include <cmath>

namespace standcal::run {

void PrintStoredAttempt(RunSession& s, const store::PlannedPosition& p, int attempt, bool passed,
                        const std::string& first_failure) {
  s.Print("[%3d/%zu] alpha %8.3f beta %8.3f  attempt %d  %s\n", p.index + 1, s.planned.size(), p.alpha_deg, p.beta_deg,
          attempt, passed ? "ok" : ("re-measure: " + first_failure).c_str());
}

void PrintEstimates(RunSession& s, const estimator::EstimationResult& r,
                    const std::vector<std::pair<std::string, double>>& truth_values, const std::string& report_dir) {
  const bool truth = !truth_values.empty();
  s.Print("\n%-24s %5s %14s %10s %22s %14s %12s%s\n", "parameter", "unit", "estimate", "bound", "a-posteriori interval",
          truth ? "true value" : "", truth ? "|error|" : "", truth ? "  inside" : "");
  int inside = 0;
  for (const auto& e : r.parameters) {
    double t = std::nan("");
    for (const auto& [name, value] : truth_values)
      if (name == e.name) t = value;
    const double bound = e.guaranteed_error.value_or(std::nan(""));
    char post[40] = "";
    if (e.a_posteriori)
      std::snprintf(post, sizeof post, "%12.5e ± %.2e", e.a_posteriori->estimate, e.a_posteriori->half_width);
    const bool ok = std::abs(e.estimate - t) <= bound &&
                    (!e.a_posteriori || std::abs(e.a_posteriori->estimate - t) <= e.a_posteriori->half_width);
    inside += ok;
    if (truth)
      s.Print("%-24s %5s %14.6e %10.3e %22s %14.6e %12.3e  %s\n", e.name.c_str(), e.unit.c_str(), e.estimate, bound,
              post, t, std::abs(e.estimate - t), ok ? "yes" : "NO");
    else
      s.Print("%-24s %5s %14.6e %10.3e %22s\n", e.name.c_str(), e.unit.c_str(), e.estimate, bound, post);
  }
  if (truth)
    s.Print(
        "\n%d of %zu estimates lie within their guaranteed bounds (and a-posteriori intervals) of the "
        "simulator's truth.\n",
        inside, r.parameters.size());
  const auto& c = r.consistency;
  if (c.checked)
    s.Print(
        "Consistency: sigma_min / sigma = %.3f (%d measurements; <= 1: every measurement fits the model within "
        "sigma). Fine stage: %d iteration(s), linearisation remainder <= %.2g sigma.\n",
        c.ratio, c.measurements, r.fine.iterations, r.fine.remainder_max_sigma);
  s.Print("Coarse calibration %s. Report: %s/report.html\n",
          r.summary.coarse_applied ? "was applied" : "was not needed", report_dir.c_str());
}

void PrintVerification(RunSession& s, const VerificationResult& v) {
  s.Print("\nVerification: %zu of %d positions no estimate used (%s; residual = compensated - stand's force)\n",
          v.points.size(), v.expected_positions, v.unit.c_str());
  if (!v.points.empty())
    s.Print("%9s %9s %9s %12s %12s  %s\n", "position", "alpha", "beta", "|residual|", "bound", "result");
  for (const VerificationPoint& p : v.points)
    s.Print("%9d %9.3f %9.3f %12.3e %12.3e  %s\n", p.index + 1, p.alpha_deg, p.beta_deg, p.residual_norm, p.bound_norm,
            p.pass ? "pass" : "FAIL");
  if (!v.error.empty()) s.Print("%s\n", v.error.c_str());
  s.Print("Verification %s.\n", v.pass() ? "passed: every residual inside its bound" : "FAILED");
}

}  // namespace standcal::run
