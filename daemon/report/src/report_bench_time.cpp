// The report's bench-time section: see report_bench_time.hpp.
#include "report_bench_time.hpp"

#include "standcal/planning/accuracy_record.hpp"
#include "standcal/planning/bench_time.hpp"
#include "standcal/report/bench_time_section.hpp"

#include <cmath>

#include "report_charts.hpp"

namespace standcal::report {

namespace {
void EmitTimes(YAML::Emitter& e, const ReportBenchTimes& t, const char* count_key) {
  e << YAML::BeginMap;
  e << YAML::Key << "moves_s" << YAML::Value << t.moves_s;
  e << YAML::Key << "settle_s" << YAML::Value << t.settle_s;
  e << YAML::Key << "block_settle_s" << YAML::Value << t.block_settle_s;
  e << YAML::Key << "dwell_s" << YAML::Value << t.dwell_s;
  if (std::isfinite(t.other_s)) e << YAML::Key << "other_s" << YAML::Value << t.other_s;
  e << YAML::Key << "total_s" << YAML::Value << t.total_s;
  e << YAML::Key << count_key << YAML::Value << t.count;
  e << YAML::EndMap;
}
}  // namespace

void EmitBenchTimeYaml(YAML::Emitter& e, const ReportData& d) {
  if (!d.bench_time) return;
  const ReportBenchTime& b = *d.bench_time;
  e << YAML::Key << "bench_time" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "unit" << YAML::Value << "stand seconds";
  e << YAML::Key << "plan" << YAML::Value << b.plan;
  e << YAML::Key << "predicted" << YAML::Value;
  EmitTimes(e, b.predicted, "positions");
  if (b.actual) {
    e << YAML::Key << "actual" << YAML::Value;
    EmitTimes(e, *b.actual, "attempts");
    if (b.predicted.total_s > 0)
      e << YAML::Key << "actual_over_predicted" << YAML::Value << b.actual->total_s / b.predicted.total_s;
  }
  if (b.characterisation_s) {
    e << YAML::Key << "characterisation_s" << YAML::Value << *b.characterisation_s;
    e << YAML::Key << "predicted_with_characterisation_s" << YAML::Value << b.predicted.total_s + *b.characterisation_s;
    if (b.actual)
      e << YAML::Key << "actual_with_characterisation_s" << YAML::Value << b.actual->total_s + *b.characterisation_s;
  }
  if (b.union_total_s) {
    e << YAML::Key << "union_positions" << YAML::Value << b.union_positions;
    e << YAML::Key << "union_predicted_total_s" << YAML::Value << *b.union_total_s;
  }
  e << YAML::EndMap;
}

std::string BenchTimeHtml(const ReportData& d) {
  if (!d.bench_time) return "";
  using charts::FormatNumber;
  using charts::XmlEscape;
  const ReportBenchTime& b = *d.bench_time;
  auto cell = [](double v) {
    return "<td class=\"num\">" + (std::isfinite(v) ? FormatNumber(v, 4) : std::string()) + "</td>";
  };
  auto row = [&](const std::string& name, const ReportBenchTimes& t, const std::string& count) {
    return "<tr><th>" + name + "</th>" + cell(t.moves_s) + cell(t.settle_s) + cell(t.block_settle_s) + cell(t.dwell_s) +
           cell(t.other_s) + cell(t.total_s) + "<td class=\"num\">" + count + "</td></tr>\n";
  };
  std::string h = "<h2>Bench time</h2>\n<p>" + XmlEscape(b.plan) +
                  ". Stand seconds (a simulator's stand clock runs faster than the wall by its time scale, "
                  "so host overheads count multiplied).</p>\n";
  h += "<table>\n<tr><th></th><th>moves</th><th>settle</th><th>block settle</th><th>dwell</th><th>other</th>"
       "<th>total</th><th>positions / attempts</th></tr>\n";
  h += row("predicted by the plan", b.predicted, std::to_string(b.predicted.count) + " positions");
  if (b.actual) h += row("taken by the run", *b.actual, std::to_string(b.actual->count) + " attempts");
  h += "</table>\n";
  if (b.actual && b.predicted.total_s > 0)
    h += "<p>actual / predicted: " + FormatNumber(b.actual->total_s / b.predicted.total_s, 3) + "</p>\n";
  if (b.characterisation_s)
    h += "<p>Before the plan, the noise characterisation of this accuracy-driven run: " +
         FormatNumber(*b.characterisation_s, 4) +
         " s (predicted with it: " + FormatNumber(b.predicted.total_s + *b.characterisation_s, 4) + " s).</p>\n";
  if (b.union_total_s)
    h += "<p>The union of the per-target plans would take " + std::to_string(b.union_positions) + " positions, " +
         FormatNumber(*b.union_total_s, 4) + " s predicted.</p>\n";
  return h;
}

std::optional<ReportBenchTime> ReportBenchTimeOf(const estimator::Plan& plan, const std::string& run_dir) {
  if (!plan.run_time) return std::nullopt;
  const estimator::RunTime& r = *plan.run_time;
  ReportBenchTime b;
  b.plan = planning::PlanKind(plan);
  b.predicted = {r.moves_s, r.settle_s, r.block_settle_s, r.dwell_s, checks::kNaN, r.total_s, r.positions};
  if (auto rec = planning::LoadBenchTime(run_dir); rec.ok()) {
    const planning::BenchTimeRecord& a = rec.value();
    b.actual = ReportBenchTimes{a.moves_s, a.settle_s, a.block_settle_s, a.dwell_s, a.other_s, a.total_s(), a.attempts};
  }
  if (auto choice = planning::LoadAccuracyChoice(run_dir);
      choice.ok() && choice->Chosen() && choice->Chosen()->characterisation_s > 0)
    b.characterisation_s = choice->Chosen()->characterisation_s;
  if (plan.joint && plan.joint->union_positions > 0) {
    b.union_positions = plan.joint->union_positions;
    b.union_total_s = plan.joint->union_run_time.total_s;
  }
  return b;
}

}  // namespace standcal::report
