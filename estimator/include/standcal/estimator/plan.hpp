#pragma once
// The calibration plan: every target's optimal guaranteed estimator over one
// admissible set, and the union of stand positions they use (each once, with
// the targets and groups that use it).
#include <optional>
#include <string>
#include <vector>

#include "standcal/config/section.hpp"
#include "standcal/estimator/admissible.hpp"
#include "standcal/estimator/guaranteed_solver.hpp"

namespace standcal::estimator {

// Everything a plan depends on, filled from YAML once at start-up.
struct PlanOptions {
  Grid grid;                                          // default: the paper's 1° grid
  Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();    // mounting: x_z = Q x_f
  SignBounds bounds;
  Convention convention = Convention::kA1;
  std::optional<double> sigma;                        // |ρ| bound, units of z (fractions of ĝ)
  SolverOptions solver;
  std::string Validate() const;
  // Reads `grid`, `mounting`, `bounds`, `convention`, `sigma`, `solver` from the
  // top level of `root` (other top-level keys are left to their owners).
  // Throws config::ConfigError (start-up only).
  static PlanOptions FromYaml(const config::Section& root);
};

struct PlanPosition {
  double alpha_deg = 0;
  double beta_deg = 0;
  std::vector<std::string> targets;  // names of the targets that use it
  std::vector<int> groups;           // 0-based groups used here (sorted, unique)
};

struct PlanSummary {
  bool ok = false;
  std::string message;
  long grid_points = 0;
  long candidates = 0;
  std::array<long, 3> candidates_per_group{0, 0, 0};
  int targets_solved = 0;
  int positions = 0;
  double admissible_seconds = 0;
  double solve_seconds = 0;
  std::string BriefReport() const;
};

struct Plan {
  PlanOptions options;
  std::vector<TargetSolution> targets;
  std::vector<PlanPosition> positions;
  PlanSummary summary;
};

// Builds the admissible set and solves every target of the convention.
Plan ComputePlan(const PlanOptions& options);
// The union of the targets' supports (positions compared to 1e-9°).
std::vector<PlanPosition> UnionOfPositions(const std::vector<TargetSolution>& targets);

// plan.yaml (contract, issue 2): `targets:` list of {name, a: {index: coeff},
// guaranteed_error, weights: [{alpha, beta, group, weight}]}, 1-based indices
// and groups; `positions:` list of {alpha, beta, targets: [names]}. Doubles at
// full precision (17 significant digits) so Σ w f̄ = a holds to 1e-8 on reading.
std::string PlanToYaml(const Plan& plan);
// Reads a plan.yaml back (for `standcal run` with a precomputed plan).
// Throws config::ConfigError naming the file and key.
Plan PlanFromYaml(const config::Section& plan_file, const PlanOptions& options);

}  // namespace standcal::estimator
