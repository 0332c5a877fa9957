#include "console.hpp"

#include <fmt/format.h>

#include <cmath>
#include <string>

namespace standcal::run {

namespace {

// printf's %Ns and %-Ns pad to N bytes; fmt pads to N code points. The
// table's columns stay as they were for text with "±" or a unit like "°".
std::string RightInBytes(const std::string& text, size_t width) {
  return text.size() >= width ? text : std::string(width - text.size(), ' ') + text;
}
std::string LeftInBytes(const std::string& text, size_t width) {
  return text.size() >= width ? text : text + std::string(width - text.size(), ' ');
}

}  // namespace

void PrintStoredAttempt(RunSession& s, const store::PlannedPosition& p, size_t positions, int attempt, bool passed,
                        const std::string& first_failure) {
  s.Print("[{:3d}/{}] alpha {:8.3f} beta {:8.3f}  attempt {}  {}\n", p.index + 1, positions, p.alpha_deg, p.beta_deg,
          attempt, passed ? "ok" : "re-measure: " + first_failure);
}

void PrintEstimates(RunSession& s, const estimator::EstimationResult& r,
                    const std::vector<std::pair<std::string, double>>& truth_values, const std::string& report_dir) {
  const bool truth = !truth_values.empty();
  s.Print("\n{:<24} {:>5} {:>14} {:>10} {:>22} {:>14} {:>12}{}\n", "parameter", "unit", "estimate", "bound",
          "a-posteriori interval", truth ? "true value" : "", truth ? "|error|" : "", truth ? "  inside" : "");
  int inside = 0;
  for (const auto& e : r.parameters) {
    double t = std::nan("");
    for (const auto& [name, value] : truth_values)
      if (name == e.name) t = value;
    const double bound = e.guaranteed_error.value_or(std::nan(""));
    const std::string post =
        e.a_posteriori ? fmt::format("{:12.5e} ± {:.2e}", e.a_posteriori->estimate, e.a_posteriori->half_width) : "";
    const bool ok = std::abs(e.estimate - t) <= bound &&
                    (!e.a_posteriori || std::abs(e.a_posteriori->estimate - t) <= e.a_posteriori->half_width);
    inside += ok;
    if (truth)
      s.Print("{} {} {:14.6e} {:10.3e} {} {:14.6e} {:12.3e}  {}\n", LeftInBytes(e.name, 24), RightInBytes(e.unit, 5),
              e.estimate, bound, RightInBytes(post, 22), t, std::abs(e.estimate - t), ok ? "yes" : "NO");
    else
      s.Print("{} {} {:14.6e} {:10.3e} {}\n", LeftInBytes(e.name, 24), RightInBytes(e.unit, 5), e.estimate, bound,
              RightInBytes(post, 22));
  }
  if (truth)
    s.Print(
        "\n{} of {} estimates lie within their guaranteed bounds (and a-posteriori intervals) of the "
        "simulator's truth.\n",
        inside, r.parameters.size());
  const auto& c = r.consistency;
  if (c.checked)
    s.Print(
        "Consistency: sigma_min / sigma = {:.3f} ({} measurements; <= 1: every measurement fits the model within "
        "sigma). Fine stage: {} iteration(s), linearisation remainder <= {:.2g} sigma.\n",
        c.ratio, c.measurements, r.fine.iterations, r.fine.remainder_max_sigma);
  s.Print("Coarse calibration {}. Report: {}/report.html\n",
          r.summary.coarse_applied ? "was applied" : "was not needed", report_dir);
}

void PrintVerification(RunSession& s, const VerificationResult& v) {
  s.Print("\nVerification: {} of {} positions no estimate used ({}; residual = compensated - stand's force)\n",
          v.points.size(), v.expected_positions, v.unit);
  if (!v.points.empty())
    s.Print("{:>9} {:>9} {:>9} {:>12} {:>12}  {}\n", "position", "alpha", "beta", "|residual|", "bound", "result");
  for (const VerificationPoint& p : v.points)
    s.Print("{:9d} {:9.3f} {:9.3f} {:12.3e} {:12.3e}  {}\n", p.index + 1, p.alpha_deg, p.beta_deg, p.residual_norm,
            p.bound_norm, p.pass ? "pass" : "FAIL");
  if (!v.error.empty()) s.Print("{}\n", v.error);
  s.Print("Verification {}.\n", v.pass() ? "passed: every residual inside its bound" : "FAILED");
}

}  // namespace standcal::run
