// The reference path: the full primal LP of MODEL.md §5 handed to COIN-OR Clp.
//   minimise Σ (w⁺ + w⁻)  subject to  Σ (w⁺ − w⁻) f̄ = a,  w⁺, w⁻ ≥ 0
// Two columns per candidate; 18 equality rows. Dual simplex returns a basic
// optimal solution, hence at most 18 non-zero weights (one per basic column).
#include <ClpSimplex.hpp>
#include <CoinPackedMatrix.hpp>

#include <chrono>

#include "solvers.hpp"

namespace standcal::estimator {
namespace {

class ClpSolver : public GuaranteedSolver {
 public:
  explicit ClpSolver(SolverOptions options) : options_(std::move(options)) {}

  std::vector<TargetSolution> SolveAll(const AdmissibleSet& set, const std::vector<Target>& targets) override {
    std::vector<TargetSolution> out;
    ClpSimplex model;
    LoadFullLp(set, model);
    for (const Target& target : targets) {
      if (!options_.clp_warm_start) LoadFullLp(set, model);
      out.push_back(SolveOne(set, target, model));
    }
    return out;
  }

 private:
  static void LoadFullLp(const AdmissibleSet& set, ClpSimplex& model) {
    const size_t n = set.candidates.size();
    std::vector<CoinBigIndex> starts;
    std::vector<int> rows;
    std::vector<double> values;
    starts.reserve(2 * n + 1);
    rows.reserve(2 * n * 7);
    values.reserve(2 * n * 7);
    for (size_t j = 0; j < n; ++j) {
      const Vector18 f = set.RegressorOf(set.candidates[j]);
      for (double sign : {1.0, -1.0}) {
        starts.push_back(CoinBigIndex(rows.size()));
        for (int i = 0; i < kNumParameters; ++i)
          if (f(i) != 0.0) {
            rows.push_back(i);
            values.push_back(sign * f(i));
          }
      }
    }
    starts.push_back(CoinBigIndex(rows.size()));
    std::vector<int> lengths(2 * n);
    for (size_t c = 0; c < 2 * n; ++c) lengths[c] = int(starts[c + 1] - starts[c]);
    CoinPackedMatrix matrix(true, kNumParameters, int(2 * n), CoinBigIndex(values.size()), values.data(), rows.data(),
                            starts.data(), lengths.data());
    std::vector<double> col_lower(2 * n, 0.0), col_upper(2 * n, COIN_DBL_MAX), cost(2 * n, 1.0);
    std::vector<double> row_bound(kNumParameters, 0.0);
    model.setLogLevel(0);
    model.loadProblem(matrix, col_lower.data(), col_upper.data(), cost.data(), row_bound.data(), row_bound.data());
  }

  TargetSolution SolveOne(const AdmissibleSet& set, const Target& target, ClpSimplex& model) {
    const auto t0 = std::chrono::steady_clock::now();
    TargetSolution s;
    s.target = target;
    for (int i = 0; i < kNumParameters; ++i) {
      model.setRowLower(i, target.a(i));
      model.setRowUpper(i, target.a(i));
    }
    // Scaling off: with Clp's default scaling the dual simplex was seen to
    // stop with status "optimal" at a point whose dual is infeasible by a
    // factor of 3 (a rotated mounting on a 10° grid). Every answer is
    // therefore checked against its dual certificate below.
    model.scaling(0);
    model.dual();
    s.iterations = model.numberIterations();
    int status = model.status();
    if (status == 0) {
      s.lp_objective = model.objectiveValue();
      const double* x = model.primalColumnSolution();
      std::vector<double> w(set.candidates.size());
      for (size_t j = 0; j < w.size(); ++j) w[j] = x[2 * j] - x[2 * j + 1];
      internal::FinishSolution(set, w, options_, s);
      Vector18 lambda;
      for (int i = 0; i < kNumParameters; ++i) lambda(i) = model.dualRowSolution()[i];
      s.dual = lambda;
      if (internal::CertifyOptimality(set, lambda, options_, s)) {
        s.status = SolveStatus::kOptimal;
        s.message =
            "Clp dual simplex: optimal after " + std::to_string(s.iterations) + " iterations, certified by the dual";
      } else {
        s.status = SolveStatus::kFailed;
        s.message = "Clp reported optimal but the dual certificate leaves a relative gap of " +
                    std::to_string(s.optimality_gap);
      }
    } else if (status == 1) {
      s.status = SolveStatus::kInfeasible;
      s.message =
          "no unbiased estimator exists on this admissible set (the target is not "
          "identifiable from the admissible positions)";
    } else {
      s.status = SolveStatus::kFailed;
      s.message = "Clp stopped with status " + std::to_string(status) + " (secondary " +
                  std::to_string(model.secondaryStatus()) + ")";
    }
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return s;
  }

  SolverOptions options_;
};

}  // namespace

std::unique_ptr<GuaranteedSolver> MakeClpSolver(const SolverOptions& options) {
  return std::make_unique<ClpSolver>(options);
}

}  // namespace standcal::estimator
