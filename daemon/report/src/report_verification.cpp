// The report's verification section: see report_verification.hpp.
#include "report_verification.hpp"

#include "report_charts.hpp"

namespace standcal::report {

using charts::FormatNumber;
using charts::XmlEscape;

namespace {
void EmitTriple(YAML::Emitter& e, const char* key, const std::array<double, checks::kNumAccelerometers>& v) {
  e << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq << v[0] << v[1] << v[2] << YAML::EndSeq;
}
}  // namespace

void EmitVerificationYaml(YAML::Emitter& e, const ReportData& d) {
  if (!d.verification) return;
  const ReportVerification& v = *d.verification;
  e << YAML::Key << "verification" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "positions" << YAML::Value << v.positions;
  e << YAML::Key << "unit" << YAML::Value << v.unit;
  e << YAML::Key << "pass" << YAML::Value << v.pass;
  if (!v.error.empty()) e << YAML::Key << "error" << YAML::Value << v.error;
  e << YAML::Key << "points" << YAML::Value << YAML::BeginSeq;
  for (const ReportVerificationPoint& p : v.points) {
    e << YAML::BeginMap;
    e << YAML::Key << "index" << YAML::Value << p.index;
    e << YAML::Key << "alpha_deg" << YAML::Value << p.alpha_deg;
    e << YAML::Key << "beta_deg" << YAML::Value << p.beta_deg;
    EmitTriple(e, "compensated", p.compensated);
    EmitTriple(e, "expected", p.expected);
    EmitTriple(e, "residual", p.residual);
    EmitTriple(e, "bound", p.bound);
    e << YAML::Key << "residual_norm" << YAML::Value << p.residual_norm;
    e << YAML::Key << "bound_norm" << YAML::Value << p.bound_norm;
    e << YAML::Key << "pass" << YAML::Value << p.pass;
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
  e << YAML::EndMap;
}

std::string VerificationHtml(const ReportData& d) {
  if (!d.verification) return "";
  const ReportVerification& v = *d.verification;
  std::string h =
      "<h2>Verification</h2>\n<p>The calibration applied to the averaged readings at " + std::to_string(v.positions) +
      " positions no estimate uses, against the specific force the stand gives there "
      "(docs/calibration.md §8); unit " +
      XmlEscape(v.unit) + ". Overall: <span class=\"" + (v.pass ? "pass\">PASS" : "fail\">FAIL") + "</span></p>\n";
  if (!v.error.empty()) h += "<p class=\"fail\">" + XmlEscape(v.error) + "</p>\n";
  h += "<table>\n<tr><th>#</th><th>reached α, β (°)</th><th>residual per axis</th><th>bound per axis</th>"
       "<th>|residual|</th><th>bound</th><th>result</th></tr>\n";
  auto triple = [](const std::array<double, checks::kNumAccelerometers>& a) {
    return FormatNumber(a[0], 3) + ", " + FormatNumber(a[1], 3) + ", " + FormatNumber(a[2], 3);
  };
  for (const ReportVerificationPoint& p : v.points) {
    h += "<tr><td class=\"num\">" + std::to_string(p.index) + "</td><td class=\"num\">" + FormatNumber(p.alpha_deg, 7) +
         ", " + FormatNumber(p.beta_deg, 7) + "</td><td class=\"num\">" + triple(p.residual) +
         "</td><td class=\"num\">" + triple(p.bound) + "</td><td class=\"num\">" + FormatNumber(p.residual_norm, 3) +
         "</td><td class=\"num\">" + FormatNumber(p.bound_norm, 3) + "</td><td class=\"" +
         (p.pass ? "pass\">pass" : "fail\">FAIL") + "</td></tr>\n";
  }
  h += "</table>\n";
  return h;
}

}  // namespace standcal::report
