// A run's predicted and actual bench time: see bench_time.hpp.
#include "standcal/planning/bench_time.hpp"

#include <yaml-cpp/yaml.h>

#include <fmt/format.h>
#include <cstdio>
#include <filesystem>

#include "standcal/common/atomic_file.hpp"
#include "standcal/planning/accuracy_record.hpp"

namespace standcal::planning {

namespace {
namespace fs = std::filesystem;
constexpr const char* kFileName = "bench_time.yaml";

std::string FormatSeconds(double s) {
  if (s >= 3600) return fmt::format("{:.0f} s ({:.1f} h)", s, s / 3600);
  if (s >= 120) return fmt::format("{:.0f} s ({:.1f} min)", s, s / 60);
  return fmt::format("{:.1f} s", s);
}
}  // namespace

BenchTimer BenchTimer::Resume(const std::string& run_dir) {
  BenchTimer t;
  t.file_ = (fs::path(run_dir) / kFileName).string();
  if (auto loaded = LoadBenchTime(run_dir); loaded.ok()) t.record_ = loaded.value();
  if (auto choice = LoadAccuracyChoice(run_dir); choice.ok() && choice->Chosen())
    t.record_.characterisation_s = choice->Chosen()->characterisation_s;
  return t;
}

void BenchTimer::Add(BenchPhase phase, StandSeconds spent) {
  const double s = spent.count();
  phases_in_attempt_s_ += s;
  switch (phase) {
    case BenchPhase::kMove:
      record_.moves_s += s;
      break;
    case BenchPhase::kSettle:
      record_.settle_s += s;
      break;
    case BenchPhase::kBlockSettle:
      record_.block_settle_s += s;
      break;
    case BenchPhase::kDwell:
      record_.dwell_s += s;
      break;
  }
}

Status BenchTimer::EndAttempt(StandSeconds spent) {
  record_.other_s += std::max(0.0, spent.count() - phases_in_attempt_s_);
  phases_in_attempt_s_ = 0;
  ++record_.attempts;
  if (file_.empty()) return OkStatus();
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::Comment("stand seconds the run's attempts took (standcal, written after every attempt)");
  out << YAML::BeginMap;
  out << YAML::Key << "attempts" << YAML::Value << record_.attempts;
  out << YAML::Key << "moves_s" << YAML::Value << record_.moves_s;
  out << YAML::Key << "settle_s" << YAML::Value << record_.settle_s;
  out << YAML::Key << "block_settle_s" << YAML::Value << record_.block_settle_s;
  out << YAML::Key << "dwell_s" << YAML::Value << record_.dwell_s;
  out << YAML::Key << "other_s" << YAML::Value << record_.other_s;
  out << YAML::Key << "total_s" << YAML::Value << record_.total_s();
  if (record_.characterisation_s > 0) {
    // An accuracy-driven run's noise characterisation, before its first attempt.
    out << YAML::Key << "characterisation_s" << YAML::Value << record_.characterisation_s;
    out << YAML::Key << "total_with_characterisation_s" << YAML::Value << record_.total_with_characterisation_s();
  }
  out << YAML::EndMap;
  if (Status st = WriteFileAtomically(file_, std::string(out.c_str()) + "\n"); !st)
    return MakeError(Error::Code::kIo, "bench time record: " + st.error().message);
  return OkStatus();
}

Result<BenchTimeRecord> LoadBenchTime(const std::string& run_dir) {
  const std::string file = (fs::path(run_dir) / kFileName).string();
  std::error_code ec;
  if (!fs::exists(file, ec)) return MakeError(Error::Code::kIo, file + ": no bench time record");
  try {
    const YAML::Node n = YAML::LoadFile(file);
    BenchTimeRecord r;
    r.attempts = n["attempts"].as<int>();
    r.moves_s = n["moves_s"].as<double>();
    r.settle_s = n["settle_s"].as<double>();
    r.block_settle_s = n["block_settle_s"].as<double>();
    r.dwell_s = n["dwell_s"].as<double>();
    r.other_s = n["other_s"].as<double>();
    if (n["characterisation_s"]) r.characterisation_s = n["characterisation_s"].as<double>();
    return r;
  } catch (const YAML::Exception& e) {
    return MakeError(Error::Code::kIo, file + ": unreadable bench time record: " + e.what());
  }
}

std::string PlanKind(const estimator::Plan& plan) {
  if (plan.joint) {
    if (plan.joint->tolerance > 0)
      return fmt::format("joint plan (plan.search {}), {} positions, every target within {:g} % of its own optimum",
                         estimator::ToString(plan.options.joint.search), plan.positions.size(),
                         100 * plan.joint->tolerance);
    return fmt::format("joint plan (plan.search {}), {} positions, every target at its own optimum",
                       estimator::ToString(plan.options.joint.search), plan.positions.size());
  }
  if (plan.summary.message.rfind("loaded from ", 0) == 0)
    return fmt::format("{} positions, {}", plan.positions.size(), plan.summary.message);
  return fmt::format("{} positions, the union of the per-target plans", plan.positions.size());
}

estimator::Plan PlanTimedWithVerification(const estimator::Plan& plan,
                                          const std::vector<store::PlannedPosition>& planned,
                                          const estimator::MotionOptions& motion) {
  if (!plan.run_time || planned.size() <= plan.positions.size()) return plan;
  estimator::Plan timed = plan;
  std::vector<std::pair<double, double>> points;
  for (const store::PlannedPosition& p : planned) points.emplace_back(p.alpha_deg, p.beta_deg);
  timed.run_time = estimator::ExpectedRunTime(points, motion);
  return timed;
}

std::vector<std::string> PlanAndBenchTimeLines(const estimator::Plan& plan, const std::string& provenance) {
  std::vector<std::string> lines;
  lines.push_back("Plan: " + PlanKind(plan) + (provenance.empty() ? std::string() : "; " + provenance));
  if (!plan.run_time) return lines;
  const estimator::RunTime& r = *plan.run_time;
  lines.push_back("Predicted bench time: " + FormatSeconds(r.total_s) + " = moves " + FormatSeconds(r.moves_s) +
                  " + settle " + FormatSeconds(r.settle_s) + " + block settle " + FormatSeconds(r.block_settle_s) +
                  " + dwell " + FormatSeconds(r.dwell_s) + " (stand time, " + std::to_string(r.positions) +
                  " positions)");
  if (plan.joint && plan.joint->union_positions > 0 && plan.joint->union_run_time.total_s > 0) {
    const estimator::RunTime& u = plan.joint->union_run_time;
    lines.push_back(
        fmt::format("  the union of the per-target plans (every target at its optimum): {} positions, {}; joint/union "
                    "{:.2f}",
                    u.positions, FormatSeconds(u.total_s), r.total_s / u.total_s));
  }
  return lines;
}

}  // namespace standcal::planning
