// The joint plan: see joint_plan.hpp for the method.
#include "standcal/estimator/joint_plan.hpp"

#include <CbcModel.hpp>
#include <CbcSolver.hpp>
#include <ClpSimplex.hpp>
#include <CoinPackedMatrix.hpp>
#include <OsiClpSolverInterface.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <numeric>
#include <set>

#include "solvers.hpp"

namespace standcal::estimator {

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
bool Debug() { static const bool d = std::getenv("STANDCAL_JOINT_DEBUG") != nullptr; return d; }

constexpr double kInf = std::numeric_limits<double>::infinity();
// Relative slack accepted as "at the optimum" (tolerance 0).
constexpr double kExactSlack = 1e-6;

// min Σ|w| subject to Σ w f̄ = a over the given regressors; +inf when infeasible.
double MinL1(const std::vector<const Vector18*>& F, const Vector18& a) {
  const int n = int(F.size());
  if (n == 0) return a.isZero() ? 0.0 : kInf;
  std::vector<int> rows, cols;
  std::vector<double> vals;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < kNumParameters; ++i)
      if ((*F[j])(i) != 0.0) {
        for (int s = 0; s < 2; ++s) {
          rows.push_back(i);
          cols.push_back(2 * j + s);
          vals.push_back(s ? -(*F[j])(i) : (*F[j])(i));
        }
      }
  CoinPackedMatrix m(true, rows.data(), cols.data(), vals.data(), CoinBigIndex(vals.size()));
  m.setDimensions(kNumParameters, 2 * n);
  std::vector<double> lo(2 * n, 0.0), up(2 * n, COIN_DBL_MAX), cost(2 * n, 1.0);
  std::vector<double> rb(a.data(), a.data() + kNumParameters);
  ClpSimplex model;
  model.setLogLevel(0);
  model.loadProblem(m, lo.data(), up.data(), cost.data(), rb.data(), rb.data());
  model.scaling(0);
  model.dual();
  if (model.status() != 0) {
    model.primal();
    if (model.status() != 0) return kInf;
  }
  return model.objectiveValue();
}

struct Pool {
  std::vector<std::pair<int, int>> points;          // pool grid points
  std::vector<std::vector<int>> candidates_at;      // per pool point: set candidate indices (all groups)
  struct Column { int candidate; int point; };
  std::vector<std::vector<Column>> columns;         // per target
  std::map<int, Vector18> regressor;                // candidate → f̄ (pool points only)
  long NumColumns() const {
    long n = 0;
    for (const auto& c : columns) n += long(c.size());
    return n;
  }
};

class JointSolver {
 public:
  JointSolver(const AdmissibleSet& set, const std::vector<TargetSolution>& own, const JointOptions& o)
      : set_(set), own_(own), o_(o) {
    const double tol = std::max(o.tolerance, 0.0);
    for (const auto& s : own) budget_.push_back(s.guaranteed_error * (1 + tol) * (1 + kExactSlack));
  }

  void BuildPool() {
    const double slack = o_.pool_slack >= 0 ? o_.pool_slack
                         : o_.tolerance <= 0 ? kExactSlack : std::max(2 * o_.tolerance, kExactSlack);
    const int K = int(own_.size());
    std::vector<Vector18> lambda(K);
    for (int k = 0; k < K; ++k) lambda[k] = own_[k].dual;
    // Normalise each dual to feasibility: max_j |f̄_jᵀλ| = 1.
    std::vector<double> maxabs(K, 0.0);
    const size_t N = set_.candidates.size();
    for (size_t j = 0; j < N; ++j) {
      const Vector18 f = set_.RegressorOf(set_.candidates[j]);
      for (int k = 0; k < K; ++k) maxabs[k] = std::max(maxabs[k], std::abs(f.dot(lambda[k])));
    }
    for (int k = 0; k < K; ++k)
      if (maxabs[k] > 0) lambda[k] /= maxabs[k];
    const int nb = set_.grid.beta.Count();
    auto key_of = [&](size_t j) {
      return long(set_.candidates[j].alpha_index) * nb + set_.candidates[j].beta_index;
    };
    // Near-tight pairs per target, and each point's popularity (the number of
    // targets with a near-tight candidate there).
    struct Entry { int candidate; float slack; };
    std::vector<std::vector<Entry>> near(K);
    std::map<long, int> popularity;
    for (size_t j = 0; j < N; ++j) {
      const Vector18 f = set_.RegressorOf(set_.candidates[j]);
      for (int k = 0; k < K; ++k) {
        const double sl = 1.0 - std::abs(f.dot(lambda[k]));
        if (sl <= slack) near[k].push_back({int(j), float(std::max(sl, 0.0))});
      }
    }
    for (int k = 0; k < K; ++k) {
      std::set<long> seen;
      for (const auto& e : near[k]) seen.insert(key_of(e.candidate));
      for (long key : seen) ++popularity[key];
    }
    // Own optimal supports are always in (they make every target feasible).
    std::vector<std::set<long>> support_keys(K);
    for (int k = 0; k < K; ++k)
      for (const auto& w : own_[k].weights) {
        const long key = long(std::llround((w.alpha_deg - set_.grid.alpha.start_deg) / set_.grid.alpha.step_deg)) * nb +
                         std::llround((w.beta_deg - set_.grid.beta.start_deg) / set_.grid.beta.step_deg);
        support_keys[k].insert(key);
      }
    // Rank each target's pairs: popular points first, then smaller slack.
    auto rank = [&](std::vector<Entry>& v) {
      std::stable_sort(v.begin(), v.end(), [&](const Entry& a, const Entry& b) {
        const int pa = popularity[key_of(a.candidate)], pb = popularity[key_of(b.candidate)];
        if (pa != pb) return pa > pb;
        return a.slack < b.slack;
      });
    };
    std::map<long, int> point_id;
    auto add_point = [&](long key, size_t j) {
      auto [it, inserted] = point_id.emplace(key, int(pool_.points.size()));
      if (inserted) pool_.points.push_back({set_.candidates[j].alpha_index, set_.candidates[j].beta_index});
      return it->second;
    };
    exact_ = true;
    for (int k = 0; k < K; ++k) {
      rank(near[k]);
      if (int(near[k].size()) > kPointsPerTarget) exact_ = false;
      int taken = 0;
      for (const auto& e : near[k]) {
        const long key = key_of(e.candidate);
        if (taken < kPointsPerTarget || support_keys[k].count(key)) {
          add_point(key, e.candidate);
          ++taken;
        }
      }
    }
    own_support_points_.clear();
    for (int k = 0; k < K; ++k)
      for (long key : support_keys[k])
        if (auto it = point_id.find(key); it != point_id.end()) own_support_points_.push_back(it->second);
    std::sort(own_support_points_.begin(), own_support_points_.end());
    own_support_points_.erase(std::unique(own_support_points_.begin(), own_support_points_.end()),
                              own_support_points_.end());
    pool_.columns.assign(K, {});
    for (int k = 0; k < K; ++k) {
      int taken = 0;
      for (const auto& e : near[k]) {
        const long key = key_of(e.candidate);
        auto it = point_id.find(key);
        if (it == point_id.end()) continue;
        if (taken < kColumnsPerTarget || support_keys[k].count(key)) {
          pool_.columns[k].push_back({e.candidate, it->second});
          ++taken;
        } else {
          exact_ = false;
        }
      }
    }
    // All admissible candidates (every group) at each pool point.
    pool_.candidates_at.assign(pool_.points.size(), {});
    for (size_t j = 0; j < N; ++j) {
      auto it = point_id.find(key_of(j));
      if (it == point_id.end()) continue;
      pool_.candidates_at[it->second].push_back(int(j));
      pool_.regressor[int(j)] = set_.RegressorOf(set_.candidates[j]);
    }
    if (Debug()) {
      std::fprintf(stderr, "joint: pool slack %g: %zu points, %ld columns:", slack, pool_.points.size(),
                   pool_.NumColumns());
      for (int k = 0; k < K; ++k) std::fprintf(stderr, " %zu", pool_.columns[k].size());
      std::fprintf(stderr, "\n");
    }
  }

  // Every target within budget on all candidates of these pool points?
  bool Feasible(const std::vector<int>& points) {
    std::vector<const Vector18*> F;
    for (int p : points)
      for (int j : pool_.candidates_at[p]) F.push_back(&pool_.regressor.at(j));
    const int K = int(own_.size());
    for (int step = 0; step < K; ++step) {
      const int k = (first_check_ + step) % K;
      ++checks_;
      if (MinL1(F, own_[k].target.a) > budget_[k] * (1 + 1e-9)) {
        first_check_ = k;
        return false;
      }
    }
    return true;
  }

  // Greedy removal, lowest score first.
  std::vector<int> Prune(std::vector<int> points, const std::vector<double>& score) {
    std::vector<int> order = points;
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return score[a] < score[b]; });
    for (int p : order) {
      std::vector<int> trial;
      for (int q : points)
        if (q != p) trial.push_back(q);
      if (Feasible(trial)) points = std::move(trial);
    }
    return points;
  }

  // The joint LP / MILP over the pool. Columns: t_p, then per target (u, v) per column.
  void BuildModel() {
    const int P = int(pool_.points.size());
    const int K = int(own_.size());
    ncols_ = P;
    col_start_.clear();
    for (int k = 0; k < K; ++k) {
      col_start_.push_back(ncols_);
      ncols_ += 2 * int(pool_.columns[k].size());
    }
    std::vector<int> rows, cols;
    std::vector<double> vals;
    row_lo_.clear();
    row_up_.clear();
    auto add_row = [&](double lo, double up) {
      row_lo_.push_back(lo);
      row_up_.push_back(up);
      return int(row_lo_.size()) - 1;
    };
    for (int k = 0; k < K; ++k) {
      const auto& C = pool_.columns[k];
      const int base = col_start_[k];
      const int eq0 = int(row_lo_.size());
      for (int i = 0; i < kNumParameters; ++i) add_row(own_[k].target.a(i), own_[k].target.a(i));
      const int budget_row = add_row(-COIN_DBL_MAX, budget_[k]);
      std::map<int, int> link_row;
      for (size_t c = 0; c < C.size(); ++c) {
        const Vector18& f = pool_.regressor.at(C[c].candidate);
        for (int i = 0; i < kNumParameters; ++i)
          if (f(i) != 0.0) {
            rows.push_back(eq0 + i); cols.push_back(base + 2 * int(c)); vals.push_back(f(i));
            rows.push_back(eq0 + i); cols.push_back(base + 2 * int(c) + 1); vals.push_back(-f(i));
          }
        auto it = link_row.find(C[c].point);
        if (it == link_row.end()) {
          const int r = add_row(-COIN_DBL_MAX, 0.0);
          it = link_row.emplace(C[c].point, r).first;
          rows.push_back(r); cols.push_back(C[c].point); vals.push_back(-budget_[k]);
        }
        for (int s = 0; s < 2; ++s) {
          rows.push_back(budget_row); cols.push_back(base + 2 * int(c) + s); vals.push_back(1.0);
          rows.push_back(it->second); cols.push_back(base + 2 * int(c) + s); vals.push_back(1.0);
        }
      }
    }
    matrix_ = CoinPackedMatrix(true, rows.data(), cols.data(), vals.data(), CoinBigIndex(vals.size()));
    matrix_.setDimensions(int(row_lo_.size()), ncols_);
    col_lo_.assign(ncols_, 0.0);
    col_up_.assign(ncols_, COIN_DBL_MAX);
    for (int p = 0; p < P; ++p) col_up_[p] = 1.0;
  }

  // Reweighted ℓ1 on the LP relaxation + pruning. Returns the best pruned set.
  std::vector<int> Reweight(int iterations) {
    const int P = int(pool_.points.size());
    std::vector<double> cost(ncols_, 0.0);
    for (int p = 0; p < P; ++p) cost[p] = 1.0;
    ClpSimplex lp;
    lp.setLogLevel(0);
    lp.loadProblem(matrix_, col_lo_.data(), col_up_.data(), cost.data(), row_lo_.data(), row_up_.data());
    // Fallback: the union of the own optimal supports (always feasible).
    std::vector<int> best = own_support_points_;
    if (!Feasible(best)) return {};
    for (int it = 0; it < iterations; ++it) {
      lp.dual();
      if (lp.status() != 0) lp.primal();
      if (lp.status() != 0) break;
      const double* x = lp.primalColumnSolution();
      std::vector<double> t(x, x + P);
      if (it == 0) lp_bound_ = lp.objectiveValue();
      std::vector<int> support;
      for (int p = 0; p < P; ++p)
        if (t[p] > 1e-7) support.push_back(p);
      if (Feasible(support)) {
        auto pruned = Prune(support, t);
        if (Debug())
          std::fprintf(stderr, "joint: reweight %d: LP %.4f, support %zu, pruned %zu\n", it, lp.objectiveValue(),
                       support.size(), pruned.size());
        if (pruned.size() < best.size()) best = pruned;
      }
      const double eps = it < 3 ? 0.2 : it < 6 ? 0.05 : 0.01;
      for (int p = 0; p < P; ++p) lp.setObjectiveCoefficient(p, 1.0 / (t[p] + eps));
    }
    return best;
  }

  // Cbc on the binary model, started from `incumbent`. Returns its best set (maybe empty).
  std::vector<int> Milp(const std::vector<int>& incumbent, double seconds, JointReport& report) {
    const int P = int(pool_.points.size());
    std::vector<double> cost(ncols_, 0.0);
    for (int p = 0; p < P; ++p) cost[p] = 1.0;
    OsiClpSolverInterface si;
    si.messageHandler()->setLogLevel(0);
    si.loadProblem(matrix_, col_lo_.data(), col_up_.data(), cost.data(), row_lo_.data(), row_up_.data());
    for (int p = 0; p < P; ++p) si.setInteger(p);
    // Incumbent: fix t to it and find weights (feasibility LP over the pool columns).
    std::vector<double> start;
    {
      ClpSimplex lp;
      lp.setLogLevel(0);
      std::vector<double> lo = col_lo_, up = col_up_;
      for (int p = 0; p < P; ++p) lo[p] = up[p] = 0.0;
      for (int p : incumbent) lo[p] = up[p] = 1.0;
      lp.loadProblem(matrix_, lo.data(), up.data(), std::vector<double>(ncols_, 0.0).data(), row_lo_.data(),
                     row_up_.data());
      lp.primal();
      if (lp.status() == 0) start.assign(lp.primalColumnSolution(), lp.primalColumnSolution() + ncols_);
    }
    CbcModel model(si);
    CbcMain0(model);
    model.setLogLevel(0);
    model.messageHandler()->setLogLevel(0);
    if (!start.empty()) model.setBestSolution(start.data(), ncols_, double(incumbent.size()), true);
    else model.setCutoff(double(incumbent.size()) - 1 + 1e-3);
    const std::string sec = std::to_string(std::max(1.0, seconds));
    const char* argv[] = {"standcal", "-log", "0", "-sec", sec.c_str(), "-threads", "0", "-solve", "-quit"};
    CbcMain1(int(sizeof argv / sizeof *argv), argv, model);
    const double bound = model.getBestPossibleObjValue();
    const bool proven = model.isProvenOptimal() || model.isProvenInfeasible();
    std::vector<int> out;
    if (model.bestSolution() && model.getObjValue() < double(incumbent.size()) + 0.5) {
      const double* x = model.bestSolution();
      for (int p = 0; p < P; ++p)
        if (x[p] > 0.5) out.push_back(p);
    }
    const int best_count = out.empty() ? int(incumbent.size()) : int(std::min(out.size(), incumbent.size()));
    report.lower_bound = proven ? best_count : std::min(best_count, int(std::ceil(bound - 1e-6)));
    report.lower_bound = std::max(report.lower_bound, int(std::ceil(lp_bound_ - 1e-6)));
    report.lower_bound = std::min(report.lower_bound, best_count);
    report.milp_status = proven ? "search complete" : model.isSecondsLimitReached() ? "time limit" : "stopped";
    if (Debug())
      std::fprintf(stderr, "joint: Cbc %s: best %d, bound %.3f (status %d, %d nodes)\n", report.milp_status.c_str(),
                   out.empty() ? -1 : int(out.size()), bound, model.status(), model.getNodeCount());
    return out;
  }

  std::vector<std::pair<int, int>> Points(const std::vector<int>& ids) const {
    std::vector<std::pair<int, int>> out;
    for (int p : ids) out.push_back(pool_.points[p]);
    return out;
  }

  const Pool& pool() const { return pool_; }
  bool exact() const { return exact_; }
  long checks() const { return checks_; }

 private:
  const AdmissibleSet& set_;
  const std::vector<TargetSolution>& own_;
  JointOptions o_;
  std::vector<double> budget_;
  Pool pool_;
  int first_check_ = 0;
  long checks_ = 0;
  double lp_bound_ = 0;
  bool exact_ = false;
  std::vector<int> own_support_points_;
  static constexpr int kPointsPerTarget = 1500;
  static constexpr int kColumnsPerTarget = 3000;
  int ncols_ = 0;
  std::vector<int> col_start_;
  CoinPackedMatrix matrix_;
  std::vector<double> col_lo_, col_up_, row_lo_, row_up_;
};

}  // namespace

AdmissibleSet RestrictToPoints(const AdmissibleSet& set, const std::vector<std::pair<int, int>>& points) {
  AdmissibleSet out;
  out.grid = set.grid;
  out.Q = set.Q;
  out.bounds = set.bounds;
  const std::set<std::pair<int, int>> wanted(points.begin(), points.end());
  for (const auto& c : set.candidates)
    if (wanted.count({c.alpha_index, c.beta_index})) {
      out.candidates.push_back(c);
      ++out.per_group[c.group];
    }
  return out;
}

JointResult ComputeJointPlan(const AdmissibleSet& set, const std::vector<TargetSolution>& own,
                             const JointOptions& joint, const SolverOptions& solver) {
  const auto t0 = Clock::now();
  JointResult r;
  r.report.tolerance = joint.tolerance;
  for (const auto& s : own)
    if (s.status != SolveStatus::kOptimal || s.dual.isZero()) {
      r.message = "target " + s.target.name + " has no certified optimum on the full grid";
      return r;
    }
  JointSolver js(set, own, joint);
  js.BuildPool();
  r.report.pool_positions = int(js.pool().points.size());
  r.report.pool_columns = js.pool().NumColumns();
  r.report.pool_exact = joint.tolerance <= 0 && joint.pool_slack < 0 && js.exact();
  js.BuildModel();
  std::vector<int> best = js.Reweight(10);
  if (best.empty()) {
    r.message = "the candidate pool cannot keep every target within tolerance (raise plan.pool_slack)";
    return r;
  }
  r.report.heuristic_positions = int(best.size());
  const double left = joint.milp_time_limit_s - Since(t0);
  std::vector<int> milp = js.Milp(best, std::max(1.0, left), r.report);
  if (!milp.empty() && milp.size() < best.size()) {
    if (js.Feasible(milp)) {
      // Cbc's set may carry a position that the exact re-solve does not need.
      milp = js.Prune(milp, std::vector<double>(js.pool().points.size(), 0.0));
      r.report.milp_positions = int(milp.size());
      best = milp;
    }
  }
  r.report.lower_bound = std::min(r.report.lower_bound, int(best.size()));

  // Re-solve every target on exactly the chosen positions (Clp, certified).
  const AdmissibleSet chosen = RestrictToPoints(set, js.Points(best));
  SolverOptions clp = solver;
  clp.kind = SolverKind::kClp;
  std::vector<Target> targets;
  for (const auto& s : own) targets.push_back(s.target);
  r.targets = MakeSolver(clp)->SolveAll(chosen, targets);
  r.ok = true;
  std::string bad;
  for (size_t k = 0; k < own.size(); ++k) {
    JointTargetReport t;
    t.name = own[k].target.name;
    t.own_optimum = own[k].guaranteed_error;
    t.joint_error = r.targets[k].guaranteed_error;
    t.ratio = t.joint_error / t.own_optimum;
    r.report.targets.push_back(t);
    if (r.targets[k].status != SolveStatus::kOptimal ||
        t.ratio > (1 + std::max(joint.tolerance, 0.0)) * (1 + kExactSlack) + 1e-9)
      bad += (bad.empty() ? "" : ", ") + t.name;
  }
  if (!bad.empty()) {
    r.ok = false;
    r.message = "re-solved on the chosen positions, not within tolerance: " + bad;
  }
  r.report.proven_optimal = r.report.lower_bound >= int(best.size());
  r.report.seconds = Since(t0);
  if (Debug()) std::fprintf(stderr, "joint: %ld exact checks, %.2f s\n", js.checks(), r.report.seconds);
  return r;
}

std::string JointOptions::Validate() const {
  if (!(tolerance >= 0 && tolerance <= 10)) return "plan.tolerance must be in [0, 10]";
  if (!(milp_time_limit_s >= 0)) return "plan.milp_time_limit_s must be >= 0";
  if (!(pool_slack < 0 || pool_slack <= 1)) return "plan.pool_slack must be <= 1";
  return "";
}

}  // namespace standcal::estimator
