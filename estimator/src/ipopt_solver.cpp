// The independent cross-check: the same LP as clp_solver.cpp, solved by
// Ipopt's primal-dual interior point (as the paper cross-checked its simplex
// solutions with an interior-point method, MODEL.md §5). An interior point
// lands in the middle of the optimal face, so its weights need not be basic;
// only the optimal value is compared with Clp's.
#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <chrono>

#include "solvers.hpp"

namespace standcal::estimator {
namespace {

using Ipopt::Index;
using Ipopt::Number;

class LpAsNlp : public Ipopt::TNLP {
 public:
  LpAsNlp(const AdmissibleSet& set, const Vector18& a) : set_(set), a_(a) {
    const size_t n = set.candidates.size();
    regressors_.resize(n);
    for (size_t j = 0; j < n; ++j) regressors_[j] = set.RegressorOf(set.candidates[j]);
    for (size_t j = 0; j < n; ++j)
      for (int i = 0; i < kNumParameters; ++i)
        if (regressors_[j](i) != 0.0) nonzeros_.push_back({int(j), i});
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& index_style) override {
    n = Index(2 * regressors_.size());
    m = kNumParameters;
    nnz_jac_g = Index(2 * nonzeros_.size());
    nnz_h_lag = 0;  // linear programme: the Hessian is zero
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index k = 0; k < n; ++k) {
      x_l[k] = 0.0;
      x_u[k] = 2e19;  // Ipopt's +infinity
    }
    for (Index i = 0; i < m; ++i) g_l[i] = g_u[i] = a_(i);
    return true;
  }
  bool get_starting_point(Index n, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    for (Index k = 0; k < n; ++k) x[k] = 1e-3;
    return true;
  }
  bool eval_f(Index n, const Number* x, bool, Number& obj) override {
    obj = 0;
    for (Index k = 0; k < n; ++k) obj += x[k];
    return true;
  }
  bool eval_grad_f(Index n, const Number*, bool, Number* grad) override {
    for (Index k = 0; k < n; ++k) grad[k] = 1.0;
    return true;
  }
  bool eval_g(Index, const Number* x, bool, Index m, Number* g) override {
    for (Index i = 0; i < m; ++i) g[i] = 0;
    for (const auto& [j, i] : nonzeros_) g[i] += (x[2 * j] - x[2 * j + 1]) * regressors_[j](i);
    return true;
  }
  bool eval_jac_g(Index, const Number*, bool, Index, Index, Index* rows, Index* cols, Number* values) override {
    size_t k = 0;
    for (const auto& [j, i] : nonzeros_) {
      if (values == nullptr) {
        rows[k] = i;
        cols[k] = 2 * j;
        rows[k + 1] = i;
        cols[k + 1] = 2 * j + 1;
      } else {
        values[k] = regressors_[j](i);
        values[k + 1] = -regressors_[j](i);
      }
      k += 2;
    }
    return true;
  }
  bool eval_h(Index, const Number*, bool, Number, Index, const Number*, bool, Index, Index*, Index*, Number*) override {
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number*, const Number*, Index m,
                         const Number*, const Number* multipliers, Number obj_value, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    objective_ = obj_value;
    weights_.assign(n / 2, 0.0);
    for (Index j = 0; j < n / 2; ++j) weights_[j] = x[2 * j] - x[2 * j + 1];
    // Ipopt's Lagrangian is f + λᵀg, so the LP dual is −λ.
    for (Index i = 0; i < m && i < kNumParameters; ++i) lambda_(i) = -multipliers[i];
  }

  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
  double objective_ = 0;
  std::vector<double> weights_;
  Vector18 lambda_ = Vector18::Zero();

 private:
  const AdmissibleSet& set_;
  Vector18 a_;
  std::vector<Vector18> regressors_;
  std::vector<std::pair<int, int>> nonzeros_;  // (candidate, row)
};

class IpoptSolver : public GuaranteedSolver {
 public:
  explicit IpoptSolver(SolverOptions options) : options_(std::move(options)) {}

  std::vector<TargetSolution> SolveAll(const AdmissibleSet& set, const std::vector<Target>& targets) override {
    std::vector<TargetSolution> out;
    for (const Target& target : targets) {
      const auto t0 = std::chrono::steady_clock::now();
      TargetSolution s;
      s.target = target;
      Ipopt::SmartPtr<LpAsNlp> nlp = new LpAsNlp(set, target.a);
      Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
      app->Options()->SetIntegerValue("print_level", 0);
      app->Options()->SetStringValue("sb", "yes");
      app->Options()->SetNumericValue("tol", options_.ipopt_tolerance);
      app->Options()->SetIntegerValue("max_iter", options_.ipopt_max_iterations);
      app->Options()->SetStringValue("mu_strategy", "adaptive");
      // Unbiasedness must hold tightly for the value to be comparable with
      // simplex; Ipopt's default constraint tolerance (1e-4) is far too loose.
      app->Options()->SetNumericValue("constr_viol_tol", options_.ipopt_tolerance);
      app->Options()->SetNumericValue("bound_relax_factor", 0.0);
      app->Options()->SetStringValue("jac_c_constant", "yes");
      app->Options()->SetStringValue("hessian_constant", "yes");
      Ipopt::ApplicationReturnStatus init = app->Initialize();
      Ipopt::ApplicationReturnStatus status =
          init == Ipopt::Solve_Succeeded ? app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(nlp)) : init;
      if (status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level) {
        s.status = SolveStatus::kOptimal;
        s.lp_objective = nlp->objective_;
        SolverOptions finish = options_;
        finish.support_threshold = std::max(options_.support_threshold, 1e-7);
        internal::FinishSolution(set, nlp->weights_, finish, s);
        // An interior point's objective approaches the optimum to ~tol; the
        // cross-check compares lp_objective, the gap is reported for people.
        SolverOptions certify = options_;
        certify.optimality_tolerance = 1e-6;
        const bool certified = internal::CertifyOptimality(set, nlp->lambda_, certify, s);
        s.message =
            std::string("Ipopt interior point: converged") +
            (certified ? ", certified by its dual" : ", dual certificate gap " + std::to_string(s.optimality_gap));
      } else if (status == Ipopt::Infeasible_Problem_Detected) {
        s.status = SolveStatus::kInfeasible;
        s.message = "Ipopt: infeasible (no unbiased estimator on this admissible set)";
      } else {
        s.status = SolveStatus::kFailed;
        s.message = "Ipopt returned status " + std::to_string(int(status));
      }
      s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      out.push_back(std::move(s));
    }
    return out;
  }

 private:
  SolverOptions options_;
};

}  // namespace

std::unique_ptr<GuaranteedSolver> MakeIpoptSolver(const SolverOptions& options) {
  return std::make_unique<IpoptSolver>(options);
}

}  // namespace standcal::estimator
