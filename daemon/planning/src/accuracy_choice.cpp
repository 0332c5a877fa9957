// The choice of an accuracy-driven run: see accuracy_choice.hpp.
#include "standcal/planning/accuracy_choice.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <cstdio>

namespace standcal::planning {

namespace {

std::string Fmt(fmt::format_string<double> format, double v) { return fmt::format(format, double{v}); }

const AccuracyTargetPrediction* Find(const AccuracyCandidate& c, const std::string& name) {
  for (const auto& t : c.targets)
    if (t.name == name) return &t;
  return nullptr;
}

// The predicted error of `name` at `c` (+inf when the plan has no such target).
double Predicted(const AccuracyCandidate& c, const std::string& name) {
  const AccuracyTargetPrediction* t = Find(c, name);
  return t ? t->total : INFINITY;
}

std::string Where(const AccuracyCandidate& c) {
  return "dwell " + Fmt("{:g}", c.dwell_s) + " s, tolerance " + Fmt("{:g}", c.tolerance) + ", σ " +
         Fmt("{:.3g}", c.sigma);
}

bool Better(const AccuracyCandidate& a, const AccuracyCandidate& b) {
  if (a.bench_time_s != b.bench_time_s) return a.bench_time_s < b.bench_time_s;
  if (a.positions != b.positions) return a.positions < b.positions;
  if (a.tolerance != b.tolerance) return a.tolerance < b.tolerance;
  return a.dwell_s < b.dwell_s;
}

}  // namespace

AccuracyChoice ChooseAccuracyRun(const std::vector<AccuracyRequirement>& requirements,
                                 std::vector<AccuracyCandidate> candidates, double coverage, const std::string& noise) {
  AccuracyChoice out;
  out.coverage = coverage;
  out.noise = noise;
  out.requirements = requirements;
  // The worst relative miss of each candidate decides its verdict.
  std::vector<double> worst_ratio(candidates.size(), 0.0);
  for (size_t i = 0; i < candidates.size(); ++i) {
    AccuracyCandidate& c = candidates[i];
    c.feasible = std::isfinite(c.sigma) && c.sigma > 0;
    if (!c.feasible) c.verdict = "no σ for this dwell (the characterisation is too short for it)";
    std::string why;
    for (const AccuracyRequirement& r : requirements) {
      const double p = Predicted(c, r.name);
      const double ratio = p / r.required;
      if (p <= r.required) continue;
      if (why.empty() || ratio > worst_ratio[i]) {
        worst_ratio[i] = ratio;
        why = "misses " + r.name + ": " + Fmt("{:.3g}", p) + " > " + Fmt("{:.3g}", r.required) + " (+" +
              Fmt("{:.1f}", 100 * (ratio - 1)) + " %)";
      }
    }
    if (!why.empty()) {
      c.feasible = false;
      c.verdict = why;
    }
  }
  for (size_t i = 0; i < candidates.size(); ++i)
    if (candidates[i].feasible && (out.chosen < 0 || Better(candidates[i], candidates[size_t(out.chosen)])))
      out.chosen = int(i);
  if (out.chosen >= 0) {
    out.ok = true;
    const AccuracyCandidate& best = candidates[size_t(out.chosen)];
    for (size_t i = 0; i < candidates.size(); ++i) {
      if (int(i) == out.chosen)
        candidates[i].verdict = "chosen";
      else if (candidates[i].feasible)
        candidates[i].verdict =
            "meets every requirement; " + Fmt("{:.0f}", candidates[i].bench_time_s - best.bench_time_s) + " s longer";
    }
  } else {
    // Refused: name every requirement that no candidate meets, with the best
    // value any candidate reaches and where.
    std::string missed;
    for (const AccuracyRequirement& r : requirements) {
      int best = -1;
      for (size_t i = 0; i < candidates.size(); ++i)
        if (best < 0 || Predicted(candidates[i], r.name) < Predicted(candidates[size_t(best)], r.name)) best = int(i);
      if (best < 0) continue;
      const double p = Predicted(candidates[size_t(best)], r.name);
      if (p <= r.required) continue;
      missed += std::string(missed.empty() ? "" : "; ") + r.name + " requires " + Fmt("{:.3g}", r.required) +
                ", the best reachable is " + Fmt("{:.3g}", p) + " (" + Where(candidates[size_t(best)]) + ")";
    }
    if (candidates.empty())
      out.message = "accuracy: no candidate run (no dwell and tolerance to try)";
    else if (!missed.empty())
      out.message = "accuracy: unreachable on this stand with this block: " + missed;
    else {
      size_t closest = 0;
      for (size_t i = 1; i < candidates.size(); ++i)
        if (worst_ratio[i] < worst_ratio[closest]) closest = i;
      out.message = "accuracy: every requirement is reachable alone but no candidate meets them all; the closest (" +
                    Where(candidates[closest]) + ") " + candidates[closest].verdict;
    }
  }
  out.candidates = std::move(candidates);
  return out;
}

std::string AccuracyChoice::BriefReport() const {
  const AccuracyCandidate* c = Chosen();
  if (!c) return message;
  return fmt::format(
      "accuracy: chose dwell {:g} s{}, joint-plan tolerance {:g}: σ = {:.3g} (coverage k = {:g}), {} positions, "
      "predicted bench time {:.0f} s = the noise characterisation {:.0f} s + the plan {:.0f} s "
      "({} candidates, {} requirements met)",
      c->dwell_s, c->shortest_dwell ? " (the shortest meeting every requirement)" : "", c->tolerance, c->sigma,
      coverage, c->positions, c->bench_time_s, c->characterisation_s, c->bench_time_s - c->characterisation_s,
      candidates.size(), requirements.size());
}

std::vector<std::string> AccuracyChoice::TableLines() const {
  std::vector<std::string> lines;
  // bench_s includes the noise characterisation (characterisation_s).
  lines.push_back("  tolerance  dwell_s  search        sigma  positions  bench_s  verdict");
  for (const AccuracyCandidate& c : candidates) {
    lines.push_back(fmt::format("  {:9g}  {:7.4g}  {:<8}  {:10.3g}  {:9}  {:7.0f}  ", c.tolerance, c.dwell_s,
                                c.shortest_dwell ? "shortest" : "ladder", c.sigma, c.positions, c.bench_time_s) +
                    c.verdict);
  }
  return lines;
}

void EmitAccuracyYaml(YAML::Emitter& e, const AccuracyChoice& a) {
  e << YAML::BeginMap;
  e << YAML::Key << "ok" << YAML::Value << a.ok;
  if (!a.message.empty()) e << YAML::Key << "message" << YAML::Value << a.message;
  e << YAML::Key << "coverage" << YAML::Value << a.coverage;
  e << YAML::Key << "noise" << YAML::Value << a.noise;
  e << YAML::Key << "chosen" << YAML::Value << a.chosen;
  e << YAML::Key << "requirements" << YAML::Value << YAML::BeginSeq;
  for (const auto& r : a.requirements)
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "parameter" << YAML::Value << r.name << YAML::Key << "required"
      << YAML::Value << r.required << YAML::EndMap;
  e << YAML::EndSeq;
  e << YAML::Key << "candidates" << YAML::Value << YAML::BeginSeq;
  for (const auto& c : a.candidates) {
    e << YAML::BeginMap;
    e << YAML::Key << "tolerance" << YAML::Value << c.tolerance;
    e << YAML::Key << "dwell_s" << YAML::Value << c.dwell_s;
    e << YAML::Key << "sigma" << YAML::Value << c.sigma;
    e << YAML::Key << "positions" << YAML::Value << c.positions;
    e << YAML::Key << "bench_time_s" << YAML::Value << c.bench_time_s;
    e << YAML::Key << "characterisation_s" << YAML::Value << c.characterisation_s;
    e << YAML::Key << "dwell_search" << YAML::Value << (c.shortest_dwell ? "shortest" : "ladder");
    e << YAML::Key << "feasible" << YAML::Value << c.feasible;
    e << YAML::Key << "verdict" << YAML::Value << c.verdict;
    e << YAML::Key << "targets" << YAML::Value << YAML::BeginSeq;
    for (const auto& t : c.targets)
      e << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value << t.name << YAML::Key << "sum_abs_w"
        << YAML::Value << t.sum_abs_w << YAML::Key << "remainder" << YAML::Value << t.remainder << YAML::Key
        << "predicted_error" << YAML::Value << t.total << YAML::EndMap;
    e << YAML::EndSeq;
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
  e << YAML::EndMap;
}

AccuracyChoice AccuracyChoiceFromYaml(const YAML::Node& n) {
  AccuracyChoice a;
  a.ok = n["ok"].as<bool>();
  if (n["message"]) a.message = n["message"].as<std::string>();
  a.coverage = n["coverage"].as<double>();
  a.noise = n["noise"].as<std::string>();
  a.chosen = n["chosen"].as<int>();
  for (const auto& r : n["requirements"])
    a.requirements.push_back({r["parameter"].as<std::string>(), r["required"].as<double>()});
  for (const auto& y : n["candidates"]) {
    AccuracyCandidate c;
    c.tolerance = y["tolerance"].as<double>();
    c.dwell_s = y["dwell_s"].as<double>();
    c.sigma = y["sigma"].as<double>();
    c.positions = y["positions"].as<int>();
    c.bench_time_s = y["bench_time_s"].as<double>();
    // Records from before the characterisation was counted have neither.
    if (y["characterisation_s"]) c.characterisation_s = y["characterisation_s"].as<double>();
    if (y["dwell_search"]) c.shortest_dwell = y["dwell_search"].as<std::string>() == "shortest";
    c.feasible = y["feasible"].as<bool>();
    c.verdict = y["verdict"].as<std::string>();
    for (const auto& t : y["targets"])
      c.targets.push_back({t["name"].as<std::string>(), t["sum_abs_w"].as<double>(), t["remainder"].as<double>(),
                           t["predicted_error"].as<double>()});
    a.candidates.push_back(std::move(c));
  }
  if (a.ok && (a.chosen < 0 || size_t(a.chosen) >= a.candidates.size()))
    throw YAML::Exception(YAML::Mark::null_mark(), "accuracy: chosen is not a candidate's index");
  return a;
}

}  // namespace standcal::planning
