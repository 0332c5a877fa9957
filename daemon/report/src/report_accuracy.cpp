// The report's accuracy section: see report_accuracy.hpp.
#include "report_accuracy.hpp"

#include <cmath>

#include "report_charts.hpp"

namespace standcal::report {

namespace {

struct RequirementRow {
  std::string name;
  double required = NAN, predicted = NAN, achieved = NAN;
  bool met() const { return achieved <= required; }
};

std::vector<RequirementRow> Rows(const ReportData& d) {
  std::vector<RequirementRow> rows;
  const planning::AccuracyCandidate* c = d.accuracy->Chosen();
  for (const planning::AccuracyRequirement& r : d.accuracy->requirements) {
    RequirementRow row{r.name, r.required};
    if (c)
      for (const auto& t : c->targets)
        if (t.name == r.name) row.predicted = t.total;
    for (const ReportParameter& p : d.parameters)
      if (p.name == r.name) row.achieved = p.guaranteed_error;
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

void EmitAccuracyReportYaml(YAML::Emitter& e, const ReportData& d) {
  if (!d.accuracy) return;
  e << YAML::Key << "accuracy" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "choice" << YAML::Value << d.accuracy->BriefReport();
  e << YAML::Key << "requirements_met" << YAML::Value;
  bool all = !d.parameters.empty();
  e << YAML::BeginSeq;
  for (const RequirementRow& r : Rows(d)) {
    all = all && r.met();
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "parameter" << YAML::Value << r.name << YAML::Key << "required"
      << YAML::Value << r.required << YAML::Key << "predicted" << YAML::Value << r.predicted << YAML::Key << "achieved"
      << YAML::Value << r.achieved << YAML::Key << "met" << YAML::Value << r.met() << YAML::EndMap;
  }
  e << YAML::EndSeq;
  e << YAML::Key << "all_met" << YAML::Value << all;
  e << YAML::Key << "run" << YAML::Value;
  planning::EmitAccuracyYaml(e, *d.accuracy);
  e << YAML::EndMap;
}

std::string AccuracyHtml(const ReportData& d) {
  if (!d.accuracy) return "";
  using charts::FormatNumber;
  using charts::XmlEscape;
  auto cell = [](double v) {
    return "<td class=\"num\">" + (std::isfinite(v) ? FormatNumber(v, 4) : std::string()) + "</td>";
  };
  std::string h = "<h2>Accuracy</h2>\n<p>" + XmlEscape(d.accuracy->BriefReport()) + ". " +
                  XmlEscape(d.accuracy->noise) +
                  ". σ(T) = k·max σ_A(T) + drift × predicted duration + resolution floor (docs/estimator.md).</p>\n";
  h += "<table>\n<tr><th>parameter</th><th>required</th><th>predicted</th><th>achieved</th><th>met</th></tr>\n";
  for (const RequirementRow& r : Rows(d))
    h += "<tr><th>" + XmlEscape(r.name) + "</th>" + cell(r.required) + cell(r.predicted) + cell(r.achieved) + "<td>" +
         (r.met() ? "yes" : "no") + "</td></tr>\n";
  h += "</table>\n<table>\n<tr><th>tolerance</th><th>dwell (s)</th><th>σ</th><th>positions</th><th>bench time (s)</th>"
       "<th>verdict</th></tr>\n";
  for (const planning::AccuracyCandidate& c : d.accuracy->candidates)
    h += "<tr>" + cell(c.tolerance) + cell(c.dwell_s) + cell(c.sigma) + "<td class=\"num\">" +
         std::to_string(c.positions) + "</td>" + cell(c.bench_time_s) + "<td>" + XmlEscape(c.verdict) + "</td></tr>\n";
  h += "</table>\n";
  return h;
}

}  // namespace standcal::report
