#pragma once
// The run's report, from a plain struct of results:
//   report.yaml    — machine-readable: metadata, parameters, checks (full precision)
//   positions.csv  — one row per planned position
//   report.svg     — the three charts in one picture
//   report.html    — self-contained page: charts (inline SVG), tables, no external assets
//
// The writers know nothing of the estimator or the store; the run loop (or the
// `standcal report` command) fills ReportData. ReportPositionsFromStore turns
// stored measurements into ReportPosition rows; residuals and parameters come
// from the estimator.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "standcal/checks/position_checks.hpp"
#include "standcal/common/result.hpp"
#include "standcal/planning/accuracy_choice.hpp"
#include "standcal/store/run_store.hpp"

namespace standcal::report {

struct ReportMetadata {
  std::string run_id;
  std::string block_serial;
  std::string stand;
  std::string config_hash;
  std::string software_version;
  std::string started_utc;
  std::string finished_utc;
  std::string generated_utc;   // empty: filled with the time of writing
  std::string state;           // run state, e.g. "completed": the store's, committed before the report is written
  std::string failure_reason;  // why the run ended failed or aborted, or stopped to be continued ("" otherwise)
  bool coarse_calibration_used = false;
  std::string convention;  // e.g. "A1" (may be empty)
  // σ, the bound on the averaged measurement error (fractions of ĝ); when set,
  // the residual chart is drawn in units of σ with the ±σ band.
  std::optional<double> sigma;
  std::string accel_unit;  // unit of the accelerometer means (block.unit)
};

struct ReportAccel {
  double mean = checks::kNaN;
  double spread = checks::kNaN;
  double trend_per_s = checks::kNaN;
};

struct ReportPosition {
  int index = 0;  // 0-based plan index, as in the store (files show it as is)
  int attempts = 1;
  double planned_alpha_deg = checks::kNaN, planned_beta_deg = checks::kNaN;
  double reached_alpha_deg = checks::kNaN, reached_beta_deg = checks::kNaN;
  std::array<ReportAccel, checks::kNumAccelerometers> accel;
  bool measured = true;  // false: planned but never measured (aborted run)
  bool passed = false;
  bool remeasured() const { return attempts > 1; }
  std::vector<std::string> failures;  // of the attempt reported
  // z_p − f̄_pᵀx̂ per accelerometer group, fractions of ĝ; NaN if not computed.
  std::array<double, checks::kNumAccelerometers> residual{checks::kNaN, checks::kNaN, checks::kNaN};
};

struct ReportParameter {
  std::string name;
  double estimate = checks::kNaN;
  double guaranteed_error = checks::kNaN;  // worst-case |estimate − true| (σ Σ|w| + remainder_error)
  std::string unit;
  std::optional<double> truth;  // known true value (simulation)
  std::optional<double> least_squares_estimate;
  std::optional<double> least_squares_worst_case_error;
  double remainder_error = checks::kNaN;  // the linearisation remainder's part of guaranteed_error
  // The a-posteriori guaranteed interval (docs/estimator.md): centre ± half width.
  std::optional<double> aposteriori_estimate;
  std::optional<double> aposteriori_half_width;
};

// The exact consistency test (docs/estimator.md §Consistency).
struct ReportConsistency {
  bool checked = false;
  double sigma_min = checks::kNaN;        // smallest σ some parameter vector fits, fractions of ĝ
  double sigma_min_lower = checks::kNaN;  // its certified lower bound
  double ratio = checks::kNaN;            // sigma_min / σ; > 1: the data contradict σ
  int measurements = 0;
  bool consistent = false;
  std::vector<int> active_positions;  // 0-based plan indices at the Chebyshev maximum
};

// The fine stage (docs/estimator.md §Estimates from measurements).
struct ReportFineStage {
  int iterations = 0;
  bool converged = false;
  double remainder_bound_max = checks::kNaN;        // largest remainder bound of a used measurement, fractions of ĝ
  double remainder_bound_max_sigma = checks::kNaN;  // the same in units of σ
};

// Bench time, stand seconds (docs/daemon.md §Bench time): what the plan
// predicted before the first move against what the run's attempts took.
struct ReportBenchTimes {
  double moves_s = checks::kNaN, settle_s = checks::kNaN, block_settle_s = checks::kNaN, dwell_s = checks::kNaN;
  double other_s = checks::kNaN;  // taken only: checks, storing, host time between the phases
  double total_s = checks::kNaN;
  int count = 0;  // predicted: positions; taken: attempts
};
struct ReportBenchTime {
  std::string plan;  // what was planned, e.g. "joint plan, tolerance 0, 27 positions"
  ReportBenchTimes predicted;
  std::optional<ReportBenchTimes> actual;  // absent: the run kept no record (older runs)
  int union_positions = 0;
  std::optional<double> union_total_s;  // a joint plan: the per-target union's prediction
  // An accuracy-driven run: its noise characterisation's stand seconds, before
  // the plan (in neither predicted nor actual: those are the plan's / the attempts').
  std::optional<double> characterisation_s;
};

// The calibration checked on the verification positions (docs/calibration.md
// §8): per position the compensated reading against the stand's specific
// force, in the readings' unit.
struct ReportVerificationPoint {
  int index = 0;                                             // 0-based stored position
  double alpha_deg = checks::kNaN, beta_deg = checks::kNaN;  // reached
  std::array<double, checks::kNumAccelerometers> compensated{checks::kNaN, checks::kNaN, checks::kNaN};
  std::array<double, checks::kNumAccelerometers> expected{checks::kNaN, checks::kNaN, checks::kNaN};
  std::array<double, checks::kNumAccelerometers> residual{checks::kNaN, checks::kNaN, checks::kNaN};
  std::array<double, checks::kNumAccelerometers> bound{checks::kNaN, checks::kNaN, checks::kNaN};
  double residual_norm = checks::kNaN, bound_norm = checks::kNaN;
  bool pass = false;
};
struct ReportVerification {
  int positions = 0;  // verification positions of the run
  std::string unit;
  std::vector<ReportVerificationPoint> points;
  std::string error;  // why it could not be evaluated
  bool pass = false;  // every position evaluated and inside its bound
};

struct ReportData {
  ReportMetadata metadata;
  std::vector<ReportPosition> positions;
  std::vector<ReportParameter> parameters;
  std::optional<ReportConsistency> consistency;
  std::optional<ReportFineStage> fine_stage;
  std::vector<std::string> assumption_violations;  // what the data contradict (empty: nothing)
  std::optional<ReportBenchTime> bench_time;
  std::optional<ReportVerification> verification;    // only for a run with verification positions
  std::optional<planning::AccuracyChoice> accuracy;  // an accuracy-driven run's choice (its accuracy.yaml)
};

struct ReportFiles {
  std::string yaml, csv, svg, html;
};

// Report rows from a store: per planned position, the latest passing attempt if
// any (else the latest attempt, else a not-measured row), attempts = how many
// were stored. Residuals are left NaN.
std::vector<ReportPosition> ReportPositionsFromStore(const std::vector<store::PlannedPosition>& plan,
                                                     const std::vector<store::MeasuredPosition>& attempts);

// Text of each file (pure; for tests and for the CLI to print).
std::string ReportYaml(const ReportData& data);
std::string PositionsCsv(const ReportData& data);
std::string ReportSvg(const ReportData& data);
std::string ReportHtml(const ReportData& data);

// Writes the four files into `out_dir` (created if missing). Each file is
// written to a temporary name, fsync'ed and renamed, so a reader never sees a
// half-written report and an earlier report survives a failed write.
Result<ReportFiles> WriteReport(const ReportData& data, const std::string& out_dir);

}  // namespace standcal::report
