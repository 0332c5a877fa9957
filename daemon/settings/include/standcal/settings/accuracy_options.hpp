#pragma once
// `accuracy:` of a run configuration: the guaranteed errors required, per
// group and/or per parameter, and how the run is chosen to meet them
// (docs/daemon.md §1 "accuracy:", docs/estimator.md §Accuracy-driven runs).
// With `accuracy:` set, σ is derived from the block's measured noise and the
// top-level `sigma:` must not be given.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "standcal/common/result.hpp"
#include "standcal/config/section.hpp"

namespace standcal::settings {

// The groups of the 18 targets (estimator::Targets, MODEL.md §3): stand_angles
// = κ, Δα − α*, ε and the mounting angles θ1–θ3 (rad); scale_factors = U_pp±;
// misalignments = Γ21, Γ31, Γ32; biases = w1–w3 (fractions of ĝ).
// "" for a name that is none of them.
std::string AccuracyGroupOf(const std::string& target_name);
const std::vector<std::string>& AccuracyGroups();

struct AccuracyOptions {
  std::map<std::string, double> groups;      // group → required guaranteed error
  std::map<std::string, double> parameters;  // target name → required (wins over its group)
  double coverage = 4.0;                     // k in σ(T) = k·σ_A(T) + …
  // Candidate dwells, stand seconds; empty = the default ladder (kDefaultDwells)
  // limited to what the block and the checks allow (ParseDaemonConfig).
  std::vector<double> dwell_s;
  // `continuous_dwell`: besides the ladder, each plan's shortest dwell (in whole
  // samples) within [min_dwell_s, max_dwell_s] meeting every requirement is a
  // candidate (planning/accuracy_dwell.hpp). Default: on unless dwell_s is given
  // (a given ladder is what the person wants tried).
  std::optional<bool> continuous_dwell;
  bool ContinuousDwell() const { return continuous_dwell.value_or(!dwell_s_given); }
  bool dwell_s_given = false;  // dwell_s came from the configuration
  // The dwells every position allows, stand seconds (filled by ParseDaemonConfig).
  double min_dwell_s = 0, max_dwell_s = 0;
  std::vector<double> tolerances{0.0, 0.05, 0.1};  // joint-plan tolerances tried
  double characterisation_s = 120.0;               // stand seconds recorded for the noise
  static constexpr double kDefaultDwells[] = {1, 2, 3, 4, 6, 8, 10, 15, 20, 30, 45, 60};
  // A dwell's Allan deviation needs averages of that length to repeat:
  // candidate dwells are at most characterisation_s / this.
  static constexpr double kCharacterisationPerDwell = 4.0;
  // The characterisation's first quarter is a settle, dropped before the
  // Allan deviation and the drift are computed (run_accuracy.cpp).
  static constexpr double kCharacterisationSettleFraction = 0.25;

  // The required guaranteed error of a target, if any.
  std::optional<double> RequiredFor(const std::string& target_name) const;
  [[nodiscard]] Status Validate() const;
  // Throws config::ConfigError naming the key (start-up only).
  static AccuracyOptions FromYaml(const config::Section& accuracy);
};

}  // namespace standcal::settings
