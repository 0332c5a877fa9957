// bench_plan [step_deg]: the whole 18-target plan of the paper's setup
// (config/paper-2022.yaml bounds, Q = I, A1) on the 1° grid by default.
// Baseline: a plain Clp solve of the same LP (default settings: scaling on,
// dual simplex, no certificate), one fresh model per target, measured in the
// same run. Printed: time per target for both and the ratio.
#include <ClpSimplex.hpp>
#include <CoinPackedMatrix.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "standcal/estimator/guaranteed_solver.hpp"

using namespace standcal::estimator;
using Clock = std::chrono::steady_clock;

static double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

int main(int argc, char** argv) {
  const double step = argc > 1 ? std::atof(argv[1]) : 1.0;
  Grid grid;
  grid.alpha.step_deg = grid.beta.step_deg = step;
  SignBounds bounds;
  bounds.v_max << 0.01356, 0, 0;
  bounds.u12 = 0.00408;
  bounds.u13 = bounds.u23 = 0.01764;
  auto t0 = Clock::now();
  const AdmissibleSet set = BuildAdmissibleSet(grid, Eigen::Matrix3d::Identity(), bounds);
  std::printf("grid %g°: %ld points, %zu admissible candidates (%zu LP columns), built in %.3f s\n", step,
              grid.NumPoints(), set.candidates.size(), 2 * set.candidates.size(), Since(t0));
  const auto targets = Targets(Convention::kA1);

  // Baseline: plain Clp.
  std::vector<double> baseline_seconds, baseline_value;
  {
    CoinPackedMatrix matrix(true, 0, 0);
    matrix.setDimensions(kNumParameters, 0);
    for (const auto& c : set.candidates) {
      const Vector18 f = set.RegressorOf(c);
      for (double sign : {1.0, -1.0}) {
        int rows[18];
        double values[18];
        int n = 0;
        for (int i = 0; i < 18; ++i)
          if (f(i) != 0) { rows[n] = i; values[n++] = sign * f(i); }
        matrix.appendCol(n, rows, values);
      }
    }
    const size_t ncol = 2 * set.candidates.size();
    std::vector<double> lo(ncol, 0.0), up(ncol, COIN_DBL_MAX), cost(ncol, 1.0);
    for (const auto& t : targets) {
      const auto s0 = Clock::now();
      ClpSimplex model;
      model.setLogLevel(0);
      std::vector<double> rhs(t.a.data(), t.a.data() + 18);
      model.loadProblem(matrix, lo.data(), up.data(), cost.data(), rhs.data(), rhs.data());
      model.dual();
      baseline_seconds.push_back(Since(s0));
      baseline_value.push_back(model.objectiveValue());
    }
  }

  SolverOptions options;
  const auto s0 = Clock::now();
  const auto solved = MakeSolver(options)->SolveAll(set, targets);
  const double total = Since(s0);

  std::printf("\n%-24s %12s %12s %12s %12s %8s\n", "target", "plain Clp s", "standcal s", "plain value",
              "certified", "ratio");
  double baseline_total = 0;
  int mismatches = 0;
  for (size_t k = 0; k < targets.size(); ++k) {
    baseline_total += baseline_seconds[k];
    const bool same = std::abs(baseline_value[k] - solved[k].guaranteed_error) <= 1e-9 * solved[k].guaranteed_error;
    mismatches += !same;
    std::printf("%-24s %12.3f %12.3f %12.6f %12.6f %8.2f%s\n", targets[k].name.c_str(), baseline_seconds[k],
                solved[k].seconds, baseline_value[k], solved[k].guaranteed_error,
                baseline_seconds[k] / std::max(solved[k].seconds, 1e-9), same ? "" : "  (values differ)");
  }
  std::printf("\n18 targets: plain Clp %.2f s (%.3f s/target), standcal %.2f s (%.3f s/target, "
              "including model loads and dual certificates); ratio %.2f×; %d value mismatches\n",
              baseline_total, baseline_total / 18, total, total / 18, baseline_total / total, mismatches);
  return 0;
}
