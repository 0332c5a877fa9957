#include "standcal/report/report.hpp"

#include <yaml-cpp/yaml.h>

#include <fmt/format.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "report_accuracy.hpp"
#include "report_bench_time.hpp"
#include "report_charts.hpp"
#include "report_verification.hpp"
#include "standcal/common/atomic_file.hpp"

namespace standcal::report {

namespace fs = std::filesystem;
using charts::FormatNumber;
using charts::XmlEscape;

namespace {

std::string Full(double v) {
  if (std::isnan(v)) return "";
  return fmt::format("{:.17g}", v);
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string Join(const std::vector<std::string>& parts, const std::string& sep) {
  std::string out;
  for (std::size_t i = 0; i < parts.size(); ++i) out += (i ? sep : "") + parts[i];
  return out;
}

std::string GeneratedTime(const ReportMetadata& m) {
  return m.generated_utc.empty() ? store::UtcNowIso8601() : m.generated_utc;
}

struct CheckCounts {
  int planned = 0, measured = 0, passed = 0, remeasured = 0, failed = 0, not_measured = 0;
};

CheckCounts Count(const ReportData& d) {
  CheckCounts c;
  for (const ReportPosition& p : d.positions) {
    ++c.planned;
    if (!p.measured) {
      ++c.not_measured;
      continue;
    }
    ++c.measured;
    if (p.passed)
      ++c.passed;
    else
      ++c.failed;
    if (p.remeasured()) ++c.remeasured;
  }
  return c;
}

}  // namespace

std::vector<ReportPosition> ReportPositionsFromStore(const std::vector<store::PlannedPosition>& plan,
                                                     const std::vector<store::MeasuredPosition>& attempts) {
  std::map<int, std::vector<const store::MeasuredPosition*>> by_index;
  for (const store::MeasuredPosition& m : attempts) by_index[m.index].push_back(&m);
  std::vector<ReportPosition> out;
  out.reserve(plan.size());
  for (const store::PlannedPosition& p : plan) {
    ReportPosition r;
    r.index = p.index;
    r.planned_alpha_deg = p.alpha_deg;
    r.planned_beta_deg = p.beta_deg;
    auto it = by_index.find(p.index);
    if (it == by_index.end() || it->second.empty()) {
      r.measured = false;
      r.attempts = 0;
      out.push_back(std::move(r));
      continue;
    }
    const auto& list = it->second;
    const store::MeasuredPosition* chosen = nullptr;
    int max_attempt = 0;
    for (const store::MeasuredPosition* m : list) {
      max_attempt = std::max(max_attempt, m->attempt);
      if (m->passed && (!chosen || !chosen->passed || m->attempt > chosen->attempt)) chosen = m;
    }
    if (!chosen)  // none passed: report the latest attempt
      for (const store::MeasuredPosition* m : list)
        if (!chosen || m->attempt > chosen->attempt) chosen = m;
    r.attempts = max_attempt;
    r.reached_alpha_deg = chosen->reached_alpha_deg;
    r.reached_beta_deg = chosen->reached_beta_deg;
    for (int k = 0; k < checks::kNumAccelerometers; ++k)
      r.accel[k] = {chosen->accel[k].kept.mean, chosen->accel[k].kept.spread, chosen->accel[k].kept.trend_per_s};
    r.passed = chosen->passed;
    r.failures = chosen->failures;
    out.push_back(std::move(r));
  }
  return out;
}

std::string ReportYaml(const ReportData& d) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);  // round-trip exact: these numbers are the result
  e << YAML::BeginMap;

  const ReportMetadata& m = d.metadata;
  e << YAML::Key << "metadata" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "run_id" << YAML::Value << m.run_id;
  e << YAML::Key << "block_serial" << YAML::Value << m.block_serial;
  e << YAML::Key << "stand" << YAML::Value << m.stand;
  e << YAML::Key << "config_hash" << YAML::Value << m.config_hash;
  e << YAML::Key << "software_version" << YAML::Value << m.software_version;
  e << YAML::Key << "started_utc" << YAML::Value << m.started_utc;
  e << YAML::Key << "finished_utc" << YAML::Value << m.finished_utc;
  e << YAML::Key << "generated_utc" << YAML::Value << GeneratedTime(m);
  e << YAML::Key << "state" << YAML::Value << m.state;
  if (!m.failure_reason.empty()) e << YAML::Key << "failure_reason" << YAML::Value << m.failure_reason;
  e << YAML::Key << "coarse_calibration_used" << YAML::Value << m.coarse_calibration_used;
  if (!m.convention.empty()) e << YAML::Key << "convention" << YAML::Value << m.convention;
  if (m.sigma) e << YAML::Key << "sigma" << YAML::Value << *m.sigma;
  if (!m.accel_unit.empty()) e << YAML::Key << "accel_unit" << YAML::Value << m.accel_unit;
  e << YAML::EndMap;

  e << YAML::Key << "parameters" << YAML::Value << YAML::BeginSeq;
  for (const ReportParameter& p : d.parameters) {
    e << YAML::BeginMap;
    e << YAML::Key << "name" << YAML::Value << p.name;
    e << YAML::Key << "estimate" << YAML::Value << p.estimate;
    e << YAML::Key << "guaranteed_error" << YAML::Value << p.guaranteed_error;
    if (std::isfinite(p.remainder_error)) e << YAML::Key << "remainder_error" << YAML::Value << p.remainder_error;
    e << YAML::Key << "unit" << YAML::Value << p.unit;
    if (p.aposteriori_estimate && p.aposteriori_half_width)
      e << YAML::Key << "a_posteriori" << YAML::Value << YAML::BeginMap << YAML::Key << "estimate" << YAML::Value
        << *p.aposteriori_estimate << YAML::Key << "half_width" << YAML::Value << *p.aposteriori_half_width
        << YAML::EndMap;
    if (p.truth) e << YAML::Key << "truth" << YAML::Value << *p.truth;
    if (p.least_squares_estimate)
      e << YAML::Key << "least_squares_estimate" << YAML::Value << *p.least_squares_estimate;
    if (p.least_squares_worst_case_error)
      e << YAML::Key << "least_squares_worst_case_error" << YAML::Value << *p.least_squares_worst_case_error;
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;

  if (d.consistency) {
    const ReportConsistency& k = *d.consistency;
    e << YAML::Key << "consistency" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "checked" << YAML::Value << k.checked;
    if (k.checked) {
      e << YAML::Key << "sigma_min" << YAML::Value << k.sigma_min;
      e << YAML::Key << "sigma_min_lower" << YAML::Value << k.sigma_min_lower;
      e << YAML::Key << "ratio" << YAML::Value << k.ratio;
      e << YAML::Key << "measurements" << YAML::Value << k.measurements;
      e << YAML::Key << "consistent" << YAML::Value << k.consistent;
      e << YAML::Key << "active_positions" << YAML::Value << YAML::Flow << YAML::BeginSeq;
      for (int i : k.active_positions) e << i;
      e << YAML::EndSeq;
    }
    e << YAML::EndMap;
  }
  if (d.fine_stage) {
    const ReportFineStage& f = *d.fine_stage;
    e << YAML::Key << "fine_stage" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "iterations" << YAML::Value << f.iterations;
    e << YAML::Key << "converged" << YAML::Value << f.converged;
    e << YAML::Key << "remainder_bound_max" << YAML::Value << f.remainder_bound_max;
    e << YAML::Key << "remainder_bound_max_sigma" << YAML::Value << f.remainder_bound_max_sigma;
    e << YAML::EndMap;
  }
  if (!d.assumption_violations.empty()) {
    e << YAML::Key << "assumption_violations" << YAML::Value << YAML::BeginSeq;
    for (const std::string& v : d.assumption_violations) e << v;
    e << YAML::EndSeq;
  }

  EmitBenchTimeYaml(e, d);
  EmitVerificationYaml(e, d);
  EmitAccuracyReportYaml(e, d);

  const CheckCounts c = Count(d);
  e << YAML::Key << "checks" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "positions_planned" << YAML::Value << c.planned;
  e << YAML::Key << "positions_measured" << YAML::Value << c.measured;
  e << YAML::Key << "positions_passed" << YAML::Value << c.passed;
  e << YAML::Key << "positions_failed" << YAML::Value << c.failed;
  e << YAML::Key << "positions_remeasured" << YAML::Value << c.remeasured;
  e << YAML::Key << "positions_not_measured" << YAML::Value << c.not_measured;
  e << YAML::Key << "failures" << YAML::Value << YAML::BeginSeq;
  for (const ReportPosition& p : d.positions) {
    if (p.failures.empty()) continue;
    e << YAML::BeginMap;
    e << YAML::Key << "index" << YAML::Value << p.index;
    e << YAML::Key << "attempts" << YAML::Value << p.attempts;
    e << YAML::Key << "passed" << YAML::Value << p.passed;
    e << YAML::Key << "reasons" << YAML::Value << YAML::BeginSeq;
    for (const std::string& r : p.failures) e << r;
    e << YAML::EndSeq << YAML::EndMap;
  }
  e << YAML::EndSeq;
  e << YAML::EndMap;

  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

std::string PositionsCsv(const ReportData& d) {
  std::string out =
      "index,attempts,measured,passed,remeasured,planned_alpha_deg,planned_beta_deg,"
      "reached_alpha_deg,reached_beta_deg";
  for (int k = 1; k <= checks::kNumAccelerometers; ++k) {
    const std::string a = "a" + std::to_string(k);
    out += "," + a + "_mean," + a + "_spread," + a + "_trend_per_s";
  }
  out += ",residual1,residual2,residual3,failures\n";
  for (const ReportPosition& p : d.positions) {
    out += std::to_string(p.index) + "," + std::to_string(p.attempts) + "," + (p.measured ? "1" : "0") + "," +
           (p.passed ? "1" : "0") + "," + (p.remeasured() ? "1" : "0") + "," + Full(p.planned_alpha_deg) + "," +
           Full(p.planned_beta_deg) + "," + Full(p.reached_alpha_deg) + "," + Full(p.reached_beta_deg);
    for (const ReportAccel& a : p.accel) out += "," + Full(a.mean) + "," + Full(a.spread) + "," + Full(a.trend_per_s);
    for (double r : p.residual) out += "," + Full(r);
    out += "," + CsvField(Join(p.failures, "; ")) + "\n";
  }
  return out;
}

std::string ReportSvg(const ReportData& d) {
  const charts::Chart charts_in_order[] = {charts::PositionsChart(d), charts::ResidualsChart(d),
                                           charts::EstimatesChart(d)};
  const int title_height = 80;
  int width = 0, height = title_height;
  for (const auto& c : charts_in_order) {
    width = std::max(width, c.width);
    height += c.height + 16;
  }
  const ReportMetadata& m = d.metadata;
  std::string s;
  s += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(width) + "\" height=\"" +
       std::to_string(height) + "\" viewBox=\"0 0 " + std::to_string(width) + " " + std::to_string(height) +
       "\" font-family=\"DejaVu Sans, Arial, sans-serif\">\n";
  s += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s += "<text x=\"20\" y=\"30\" font-size=\"20\" font-weight=\"bold\">Calibration report — run " + XmlEscape(m.run_id) +
       "</text>\n";
  s += "<text x=\"20\" y=\"50\" font-size=\"12\" fill=\"#444\">block " + XmlEscape(m.block_serial) + " · stand " +
       XmlEscape(m.stand) + " · run " + XmlEscape(m.state) + " · " + XmlEscape(m.started_utc) + " → " +
       XmlEscape(m.finished_utc) + "</text>\n";
  s += "<text x=\"20\" y=\"66\" font-size=\"12\" fill=\"#444\">software " + XmlEscape(m.software_version) +
       " · config sha256 " + XmlEscape(m.config_hash.substr(0, 16)) + " · coarse calibration " +
       (m.coarse_calibration_used ? "used" : "not used") +
       (m.convention.empty() ? "" : " · convention " + XmlEscape(m.convention)) + "</text>\n";
  int y = title_height;
  for (const auto& c : charts_in_order) {
    // A nested <svg> positions each chart; its own viewBox keeps coordinates local.
    std::string inner = c.svg;
    const std::string open = "<svg ";
    inner.replace(0, open.size(), "<svg x=\"0\" y=\"" + std::to_string(y) + "\" ");
    s += inner + "\n";
    y += c.height + 16;
  }
  s += "</svg>\n";
  return s;
}

std::string ReportHtml(const ReportData& d) {
  const ReportMetadata& m = d.metadata;
  const CheckCounts c = Count(d);
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += "<title>standcal report " + XmlEscape(m.run_id) + "</title>\n";
  h += "<style>\n"
       "body{font-family:'DejaVu Sans',Arial,sans-serif;margin:24px;color:#222;max-width:1000px}\n"
       "h1{font-size:22px}h2{font-size:17px;margin-top:28px;border-bottom:1px solid #ccc}\n"
       "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;padding:3px 8px}\n"
       "th{background:#f3f3f3;text-align:left}td.num{text-align:right;font-variant-numeric:tabular-nums}\n"
       ".fail{color:#b00020}.pass{color:#1b7f3b}.warn{color:#b36b00}\n"
       "</style>\n</head>\n<body>\n";
  h += "<h1>Calibration report — run " + XmlEscape(m.run_id) + "</h1>\n";
  h += "<table>\n";
  auto row = [&](const std::string& k, const std::string& v) {
    h += "<tr><th>" + XmlEscape(k) + "</th><td>" + XmlEscape(v) + "</td></tr>\n";
  };
  row("Block serial", m.block_serial);
  row("Stand", m.stand);
  row("State", m.state);
  if (!m.failure_reason.empty()) row("Reason", m.failure_reason);
  row("Started (UTC)", m.started_utc);
  row("Finished (UTC)", m.finished_utc);
  row("Report generated (UTC)", GeneratedTime(m));
  row("Software version", m.software_version);
  row("Configuration SHA-256", m.config_hash);
  row("Coarse calibration used", m.coarse_calibration_used ? "yes" : "no");
  if (!m.convention.empty()) row("Convention", m.convention);
  if (m.sigma) row("σ (bound on averaged measurement error, fractions of ĝ)", FormatNumber(*m.sigma, 6));
  if (d.consistency && d.consistency->checked)
    row("Consistency: σ_min / σ (≤ 1: the data fit the model within σ)",
        FormatNumber(d.consistency->ratio, 3) + " (σ_min " + FormatNumber(d.consistency->sigma_min, 3) + ", " +
            std::to_string(d.consistency->measurements) + " measurements" +
            (d.consistency->consistent ? ")" : "; INCONSISTENT)"));
  if (d.fine_stage)
    row("Fine stage", std::to_string(d.fine_stage->iterations) + " iteration(s)" +
                          (d.fine_stage->converged ? ", converged" : ", NOT converged") +
                          "; linearisation remainder ≤ " + FormatNumber(d.fine_stage->remainder_bound_max_sigma, 3) +
                          " σ per measurement");
  for (const std::string& v : d.assumption_violations) row("Assumption contradicted", v);
  if (d.verification)
    row("Verification (positions no estimate used)",
        std::to_string(d.verification->positions) + " positions: " + (d.verification->pass ? "PASS" : "FAIL"));
  row("Positions", std::to_string(c.planned) + " planned, " + std::to_string(c.passed) + " passed, " +
                       std::to_string(c.failed) + " failed, " + std::to_string(c.remeasured) + " re-measured, " +
                       std::to_string(c.not_measured) + " not measured");
  h += "</table>\n";

  h += "<h2>Estimates</h2>\n" + charts::EstimatesChart(d).svg + "\n";
  h += "<table>\n<tr><th>parameter</th><th>estimate</th><th>guaranteed error</th><th>unit</th>"
       "<th>a-posteriori interval</th><th>truth</th><th>least squares</th><th>LS worst-case error</th></tr>\n";
  for (const ReportParameter& p : d.parameters) {
    std::string truth_cell = p.truth ? FormatNumber(*p.truth, 6) : "";
    std::string cls;
    if (p.truth && std::abs(p.estimate - *p.truth) > p.guaranteed_error) cls = " class=\"fail\"";
    h += "<tr><td>" + XmlEscape(p.name) + "</td><td class=\"num\">" + FormatNumber(p.estimate, 6) +
         "</td><td class=\"num\">" + FormatNumber(p.guaranteed_error, 3) + "</td><td>" + XmlEscape(p.unit) +
         "</td><td class=\"num\">" +
         (p.aposteriori_estimate ? FormatNumber(*p.aposteriori_estimate, 6) + " ± " +
                                       FormatNumber(p.aposteriori_half_width.value_or(checks::kNaN), 3)
                                 : "") +
         "</td><td class=\"num\"" + cls + ">" + truth_cell + "</td><td class=\"num\">" +
         (p.least_squares_estimate ? FormatNumber(*p.least_squares_estimate, 6) : "") + "</td><td class=\"num\">" +
         (p.least_squares_worst_case_error ? FormatNumber(*p.least_squares_worst_case_error, 3) : "") + "</td></tr>\n";
  }
  h += "</table>\n";

  h += VerificationHtml(d);
  h += BenchTimeHtml(d);
  h += AccuracyHtml(d);
  h += "<h2>Positions</h2>\n" + charts::PositionsChart(d).svg + "\n";
  h += "<h2>Residuals</h2>\n" + charts::ResidualsChart(d).svg + "\n";

  h += "<h2>Check failures</h2>\n";
  bool any = false;
  for (const ReportPosition& p : d.positions) {
    if (p.failures.empty()) continue;
    if (!any) h += "<ul>\n";
    any = true;
    h += std::string("<li><span class=\"") + (p.passed ? "warn" : "fail") + "\">position " + std::to_string(p.index) +
         "</span> (α " + FormatNumber(p.planned_alpha_deg) + "°, β " + FormatNumber(p.planned_beta_deg) + "°, " +
         std::to_string(p.attempts) + " attempt(s)):<ul>";
    for (const std::string& r : p.failures) h += "<li>" + XmlEscape(r) + "</li>";
    h += "</ul></li>\n";
  }
  h += any ? "</ul>\n" : "<p class=\"pass\">None.</p>\n";

  h += "<h2>Positions table</h2>\n<details><summary>" + std::to_string(d.positions.size()) +
       " positions</summary>\n<table>\n<tr><th>#</th><th>planned α, β (°)</th>"
       "<th>reached α, β (°)</th><th>attempts</th><th>checks</th>";
  for (int k = 1; k <= checks::kNumAccelerometers; ++k)
    h += "<th>a" + std::to_string(k) + " mean" + (m.accel_unit.empty() ? "" : " (" + XmlEscape(m.accel_unit) + ")") +
         "</th>";
  h += "</tr>\n";
  for (const ReportPosition& p : d.positions) {
    const char* cls = !p.measured ? "" : p.passed ? (p.remeasured() ? "warn" : "pass") : "fail";
    const char* word = !p.measured ? "not measured"
                       : p.passed  ? (p.remeasured() ? "pass (re-measured)" : "pass")
                                   : "fail";
    h += "<tr><td class=\"num\">" + std::to_string(p.index) + "</td><td class=\"num\">" +
         FormatNumber(p.planned_alpha_deg, 6) + ", " + FormatNumber(p.planned_beta_deg, 6) + "</td><td class=\"num\">" +
         FormatNumber(p.reached_alpha_deg, 7) + ", " + FormatNumber(p.reached_beta_deg, 7) + "</td><td class=\"num\">" +
         std::to_string(p.attempts) + "</td><td class=\"" + cls + "\">" + word + "</td>";
    for (const ReportAccel& a : p.accel) h += "<td class=\"num\">" + FormatNumber(a.mean, 9) + "</td>";
    h += "</tr>\n";
  }
  h += "</table>\n</details>\n</body>\n</html>\n";
  return h;
}

Result<ReportFiles> WriteReport(const ReportData& data, const std::string& out_dir) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return MakeError(Error::Code::kIo, out_dir + ": cannot create: " + ec.message());
  ReportData d = data;
  // One timestamp for all four files.
  if (d.metadata.generated_utc.empty()) d.metadata.generated_utc = store::UtcNowIso8601();
  const fs::path dir(out_dir);
  ReportFiles files{(dir / "report.yaml").string(), (dir / "positions.csv").string(), (dir / "report.svg").string(),
                    (dir / "report.html").string()};
  if (Status s = WriteFileAtomically(files.yaml, ReportYaml(d)); !s) return s.error();
  if (Status s = WriteFileAtomically(files.csv, PositionsCsv(d)); !s) return s.error();
  if (Status s = WriteFileAtomically(files.svg, ReportSvg(d)); !s) return s.error();
  if (Status s = WriteFileAtomically(files.html, ReportHtml(d)); !s) return s.error();
  return files;
}

}  // namespace standcal::report
