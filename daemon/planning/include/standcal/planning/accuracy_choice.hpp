#pragma once
// The choice of an accuracy-driven run (docs/estimator.md §Accuracy-driven
// runs): among candidate (joint-plan tolerance, dwell) pairs, each with its
// σ(T) and every target's predicted guaranteed error σ·Σ|w| + remainder, the
// feasible one (every requirement met) with the least predicted bench time.
// Pure: the run step (run_accuracy.cpp) fills the candidates. Kept in the run
// directory (accuracy.yaml) and in the report (report.yaml `accuracy:`).
#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

namespace standcal::planning {

struct AccuracyRequirement {
  std::string name;     // a target's name (estimator::Targets)
  double required = 0;  // the guaranteed error asked for, in the target's unit
};

struct AccuracyTargetPrediction {
  std::string name;
  double sum_abs_w = 0;  // c_k = Σ|w| of the plan's estimator (units of σ)
  double remainder = 0;  // the linearisation remainder's part, predicted
  double total = 0;      // σ·c_k + remainder
};

struct AccuracyCandidate {
  double tolerance = 0;  // the joint plan's tolerance (0 for the union or a plan file)
  double dwell_s = 0;    // stand seconds
  double sigma = 0;      // σ(T), fractions of ĝ
  int positions = 0;
  // Predicted stand seconds: the noise characterisation (before the plan) +
  // the plan's moves + settle + block settle + dwell.
  double bench_time_s = 0;
  double characterisation_s = 0;  // the part of bench_time_s that is the characterisation
  // The dwell is the plan's shortest meeting every requirement (whole samples,
  // accuracy_dwell.hpp), not a ladder dwell.
  bool shortest_dwell = false;
  std::vector<AccuracyTargetPrediction> targets;
  // Filled by ChooseAccuracyRun:
  bool feasible = false;
  std::string verdict;  // "chosen", why rejected
};

struct AccuracyChoice {
  bool ok = false;
  std::string message;  // unreachable: which parameter, the best reachable value
  int chosen = -1;      // index into candidates
  double coverage = 0;  // the coverage factor k used for σ(T)
  std::string noise;    // the characterisation's BriefReport
  std::vector<AccuracyRequirement> requirements;
  std::vector<AccuracyCandidate> candidates;
  const AccuracyCandidate* Chosen() const { return ok && chosen >= 0 ? &candidates[size_t(chosen)] : nullptr; }
  std::string BriefReport() const;              // one line: the choice, or why none
  std::vector<std::string> TableLines() const;  // header + a line per candidate
};

// Marks every candidate feasible or not (with its verdict) and picks the
// feasible one with the least bench time (ties: fewer positions, then the
// smaller tolerance, then the shorter dwell). With none feasible: ok false and
// a message naming each requirement no candidate meets... or, when each is met
// by some candidate but never all together, the closest candidate, with the
// best reachable value of every missed parameter and where it is reached.
AccuracyChoice ChooseAccuracyRun(const std::vector<AccuracyRequirement>& requirements,
                                 std::vector<AccuracyCandidate> candidates, double coverage, const std::string& noise);

// The choice as a YAML map (report.yaml `accuracy:`, the run directory's accuracy.yaml).
void EmitAccuracyYaml(YAML::Emitter& e, const AccuracyChoice& choice);
// Reads it back; throws YAML::Exception on a malformed document.
AccuracyChoice AccuracyChoiceFromYaml(const YAML::Node& node);

}  // namespace standcal::planning
