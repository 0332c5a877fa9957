// Whole-grid exchange search for the joint plan (tolerance > 0).
//
// Why: the pool stages of joint_plan.cpp only ever see positions where some
// target is (nearly) tight, and only columns within the pool slack. At
// tolerance > 0 a small plan may well need positions that are tight for no
// target but good for many at once; the pool cannot offer them. This stage
// searches the whole grid, the way exchange algorithms for optimal designs
// do (Fedorov's exchange), with the subset LPs solved exactly:
//
//  * v_k(S) = min Σ|w| over unbiased estimators of target k that use the
//    admissible candidates at the positions S only (the LP of MODEL.md §5
//    restricted to S), solved by Clp per target with warm starts. S is
//    within budget when v_k(S) ≤ B_k = (1 + tol)·opt_k for every k.
//  * The penalty Φ(S) = Σ_k max(0, v_k(S)/B_k − 1) is 0 exactly on
//    within-budget sets.
//  * Pricing: for a violated target, the dual y_k of its subset LP says how
//    fast a candidate j would lower v_k per unit weight, |f̄_jᵀy_k| − 1 when
//    positive (the reduced cost of the column ±f̄_j). Positions of the whole
//    grid are scored by that over the violated targets (one pass, regressors
//    held as floats); the best-scored are then tried exactly.
//  * A move swaps one position of S for one probe (the best swap found,
//    tabu on the reverse move for a few iterations, so the search walks
//    across plateaus instead of cycling).
// Starting from a within-budget set of s positions, the position whose loss
// hurts least is dropped, and moves are made until Φ = 0 (then again from
// s − 1) or until too many moves pass without a new lowest Φ.
#include "joint_exchange.hpp"

#include <ClpSimplex.hpp>
#include <CoinPackedMatrix.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <numeric>
#include <unordered_map>

namespace standcal::estimator {

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
bool Debug() {
  static const bool d = std::getenv("STANDCAL_JOINT_DEBUG") != nullptr;
  return d;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

// The admissible candidates of the grid grouped by position, with their
// regressors as floats (pricing only; the subset LPs use doubles).
struct GridPositions {
  std::vector<long> key;                                           // position → α index · nβ + β index
  std::vector<std::vector<int>> members;                           // position → candidate indices
  std::unordered_map<long, int> id;                                // key → position
  Eigen::Matrix<float, kNumParameters, Eigen::Dynamic> regressor;  // per candidate

  explicit GridPositions(const AdmissibleSet& set) {
    const int nb = set.grid.beta.Count();
    const long n = long(set.candidates.size());
    regressor.resize(kNumParameters, n);
    for (long j = 0; j < n; ++j) {
      const Candidate& c = set.candidates[size_t(j)];
      const long k = long(c.alpha_index) * nb + c.beta_index;
      auto [it, fresh] = id.emplace(k, int(key.size()));
      if (fresh) {
        key.push_back(k);
        members.emplace_back();
      }
      members[size_t(it->second)].push_back(int(j));
      regressor.col(j) = set.RegressorOf(c).cast<float>();
    }
  }
  int size() const { return int(key.size()); }
};

// Every target's subset LP over a universe of positions U (the current set
// plus the probes), one Clp model per target: columns ±f̄_j for the
// candidates at U, cost 1, and elastic columns ±e_i at a high cost so a set
// that does not span a_k still has a solution (and a bounded dual) instead
// of being infeasible. A position is switched on or off by the upper bounds
// of its columns; re-solves are warm-started dual simplex (only bounds move).
class SubsetLps {
 public:
  SubsetLps(const AdmissibleSet& set, const GridPositions& grid, const std::vector<Vector18>& targets,
            const std::vector<double>& budget)
      : set_(set), grid_(grid), targets_(targets), budget_(budget) {}

  void Build(const std::vector<int>& universe) {
    columns_of_.assign(universe.size(), {});
    std::vector<int> rows, cols;
    std::vector<double> vals;
    int c = 0;
    for (size_t u = 0; u < universe.size(); ++u)
      for (int j : grid_.members[size_t(universe[u])]) {
        const Vector18 f = set_.RegressorOf(set_.candidates[size_t(j)]);
        for (const double sign : {1.0, -1.0}) {
          for (int i = 0; i < kNumParameters; ++i)
            if (f(i) != 0.0) {
              rows.push_back(i);
              cols.push_back(c);
              vals.push_back(sign * f(i));
            }
          columns_of_[u].push_back(c++);
        }
      }
    const int real = c;
    for (int i = 0; i < kNumParameters; ++i)
      for (const double sign : {1.0, -1.0}) {
        rows.push_back(i);
        cols.push_back(c++);
        vals.push_back(sign);
      }
    CoinPackedMatrix matrix(true, rows.data(), cols.data(), vals.data(), CoinBigIndex(vals.size()));
    matrix.setDimensions(kNumParameters, c);
    models_.assign(targets_.size(), ClpSimplex());
    std::vector<double> lo(size_t(c), 0.0), up(size_t(c), 0.0), cost(size_t(c), 1.0);
    for (int e = real; e < c; ++e) up[size_t(e)] = COIN_DBL_MAX;
    for (size_t k = 0; k < targets_.size(); ++k) {
      // Elastic cost: far above any within-budget Σ|w|, so it is used only
      // when the set cannot represent a_k at all.
      for (int e = real; e < c; ++e) cost[size_t(e)] = 1e3 * budget_[k];
      std::vector<double> rhs(targets_[k].data(), targets_[k].data() + kNumParameters);
      ClpSimplex& m = models_[k];
      m.setLogLevel(0);
      m.loadProblem(matrix, lo.data(), up.data(), cost.data(), rhs.data(), rhs.data());
      m.scaling(0);
    }
    value_.assign(targets_.size(), kInf);
  }

  void Set(int u, bool on) {
    for (auto& m : models_)
      for (int c : columns_of_[size_t(u)]) m.setColumnUpper(c, on ? COIN_DBL_MAX : 0.0);
  }
  void SetForTarget(int k, int u, bool on) {
    for (int c : columns_of_[size_t(u)]) models_[size_t(k)].setColumnUpper(c, on ? COIN_DBL_MAX : 0.0);
  }
  double Solve(int k) {
    ClpSimplex& m = models_[size_t(k)];
    m.dual();
    ++solves_;
    value_[size_t(k)] = m.status() == 0 ? m.objectiveValue() : kInf;
    return value_[size_t(k)];
  }
  void SolveAll() {
    for (int k = 0; k < int(models_.size()); ++k) Solve(k);
  }
  double Excess(int k) const { return std::max(0.0, value_[size_t(k)] / budget_[size_t(k)] - 1.0); }
  double Penalty() const {
    double s = 0;
    for (int k = 0; k < int(models_.size()); ++k) s += Excess(k);
    return s;
  }
  bool Uses(int k, int u) const {
    const double* x = models_[size_t(k)].primalColumnSolution();
    for (int c : columns_of_[size_t(u)])
      if (x[c] > 1e-12) return true;
    return false;
  }
  Vector18 Dual(int k) const {
    Vector18 y;
    const double* d = models_[size_t(k)].dualRowSolution();
    for (int i = 0; i < kNumParameters; ++i) y(i) = d[i];
    return y;
  }
  double value(int k) const { return value_[size_t(k)]; }
  long solves() const { return solves_; }

 private:
  const AdmissibleSet& set_;
  const GridPositions& grid_;
  const std::vector<Vector18>& targets_;
  const std::vector<double>& budget_;
  std::vector<std::vector<int>> columns_of_;
  std::vector<ClpSimplex> models_;
  std::vector<double> value_;
  long solves_ = 0;
};

}  // namespace

ExchangeResult WholeGridExchange(const AdmissibleSet& set, const std::vector<Vector18>& targets,
                                 const std::vector<double>& budget, const std::vector<long>& start, double seconds) {
  const auto t0 = Clock::now();
  ExchangeResult r;
  r.positions = start;
  if (long(set.candidates.size()) > kExchangeMaxCandidates) {
    r.status = "skipped";
    return r;
  }
  if (start.empty() || seconds <= 0) {
    r.status = "nothing to do";
    return r;
  }
  const GridPositions grid(set);
  const int K = int(targets.size());
  const int G = grid.size();
  SubsetLps lps(set, grid, targets, budget);

  constexpr int kProbes = 32;       // whole-grid positions tried exactly per move
  constexpr int kTabu = 6;          // moves during which a swapped pair may not swap back
  constexpr int kStall = 40;        // moves without a new lowest penalty before giving up
  constexpr int kDropAttempts = 3;  // walks from one within-budget set, each from another drop
  constexpr double kWithin = 1e-9;  // penalty counted as 0 (Clp's own tolerances are 1e-7)

  std::vector<int> cur;
  for (long k : start)
    if (auto it = grid.id.find(k); it != grid.id.end()) cur.push_back(it->second);
  std::vector<int> added_at(size_t(G), -1000), removed_at(size_t(G), -1000);
  std::vector<char> in(size_t(G), 0);  // cur's members (set at each walk's start)

  // The subset LPs over `members` ∪ `probes`, solved with the members on
  // (universe index u < members.size()) and the probes off.
  auto solve_on = [&](const std::vector<int>& members, const std::vector<int>& probes = {}) {
    std::vector<int> universe = members;
    universe.insert(universe.end(), probes.begin(), probes.end());
    lps.Build(universe);
    for (int u = 0; u < int(members.size()); ++u) lps.Set(u, true);
    lps.SolveAll();
  };

  // The positions of the whole grid, outside the current set and not just
  // removed, that the violated targets' duals on `members` price best: Σ
  // over the violated k and the position's candidates of (|f̄ᵀy_k| − 1)/B_k
  // when positive, the rate at which weight there would lower the penalty.
  int iteration = 0;
  auto Price = [&](const std::vector<int>& members) {
    solve_on(members);
    std::vector<int> violated;
    for (int k = 0; k < K; ++k)
      if (lps.Excess(k) > 0) violated.push_back(k);
    std::vector<int> out;
    if (violated.empty()) return out;
    Eigen::Matrix<float, kNumParameters, Eigen::Dynamic> Y(kNumParameters, int(violated.size()));
    Eigen::VectorXf threshold(int(violated.size()));
    for (size_t v = 0; v < violated.size(); ++v) {
      Y.col(int(v)) = (lps.Dual(violated[v]) / budget[size_t(violated[v])]).cast<float>();
      threshold(int(v)) = float(1.0 / budget[size_t(violated[v])]);
    }
    const Eigen::MatrixXf dots = grid.regressor.transpose() * Y;  // candidates × violated
    std::vector<std::pair<float, int>> scored;
    for (int p = 0; p < G; ++p) {
      if (in[size_t(p)] || iteration - removed_at[size_t(p)] < kTabu) continue;  // `in`: the set before the move
      float s = 0;
      for (int j : grid.members[size_t(p)])
        for (int v = 0; v < int(violated.size()); ++v) s += std::max(0.0f, std::abs(dots(j, v)) - threshold(v));
      if (s > 0) scored.push_back({s, p});
    }
    const size_t top = std::min(scored.size(), size_t(kProbes));
    std::partial_sort(scored.begin(), scored.begin() + long(top), scored.end(), std::greater<>());
    for (size_t i = 0; i < top; ++i) out.push_back(scored[i].second);
    return out;
  };
  bool timed_out = false;
  // The last within-budget set; a failed search from it is retried with the
  // next-best drop (a different start of the walk), up to kDropAttempts.
  std::vector<int> feasible = cur;
  int attempt = 0;
  while (!timed_out && feasible.size() > 1 && attempt < std::min(kDropAttempts, int(feasible.size()))) {
    cur = feasible;
    std::fill(in.begin(), in.end(), 0);
    for (int p : cur) in[size_t(p)] = 1;
    // Rank the members by how much their loss raises Φ.
    solve_on(cur);
    std::vector<std::pair<double, int>> drops;
    for (int u = 0; u < int(cur.size()); ++u) {
      lps.Set(u, false);
      lps.SolveAll();
      drops.push_back({lps.Penalty(), u});
      lps.Set(u, true);
    }
    std::stable_sort(drops.begin(), drops.end());
    const double drop_penalty = drops[size_t(attempt)].first;
    const int drop = drops[size_t(attempt)].second;
    if (!(drop_penalty < kInf)) break;  // the subset LPs failed (numerical trouble): keep the last set
    in[size_t(cur[size_t(drop)])] = 0;
    removed_at[size_t(cur[size_t(drop)])] = iteration;
    cur.erase(cur.begin() + drop);
    double best_phi = drop_penalty;
    int since_best = 0;
    if (Debug())
      std::fprintf(stderr, "joint exchange: %zu positions, after the drop penalty %.4g\n", cur.size(), best_phi);
    while (best_phi > kWithin && since_best < kStall) {
      if (Since(t0) > seconds) {
        timed_out = true;
        break;
      }
      // For each member that may leave: without it, price the whole grid
      // with the violated targets' duals and try the best-priced positions
      // exactly in its place. The move is the best (member, position) pair.
      const int n = int(cur.size());
      double move_phi = kInf;
      int p_in = -1, move_out = -1;
      for (int out = 0; out < n; ++out) {
        if (iteration - added_at[size_t(cur[size_t(out)])] < kTabu) continue;
        std::vector<int> rest = cur;
        rest.erase(rest.begin() + out);
        const std::vector<int> probes = Price(rest);
        if (probes.empty()) continue;
        solve_on(rest, probes);
        std::vector<int> violated;
        for (int k = 0; k < K; ++k)
          if (lps.Excess(k) > 0) violated.push_back(k);
        for (int e = 0; e < int(probes.size()); ++e) {
          const int u = n - 1 + e;
          lps.Set(u, true);
          for (int k : violated) lps.Solve(k);  // adding only lowers v_k: the others stay within
          if (const double phi = lps.Penalty(); phi < move_phi - 1e-12) {
            move_phi = phi;
            p_in = probes[size_t(e)];
            move_out = out;
          }
          lps.Set(u, false);
        }
        for (int k : violated) lps.Solve(k);
      }
      if (p_in < 0) break;
      const int p_out = cur[size_t(move_out)];
      in[size_t(p_out)] = 0;
      in[size_t(p_in)] = 1;
      removed_at[size_t(p_out)] = added_at[size_t(p_in)] = iteration;
      cur[size_t(move_out)] = p_in;
      ++iteration;
      if (move_phi < best_phi - 1e-12) {
        best_phi = move_phi;
        since_best = 0;
      } else {
        ++since_best;
      }
      if (Debug() && iteration % 10 == 0)
        std::fprintf(stderr, "joint exchange: move %d, %zu positions, penalty %.4g (lowest %.4g), %.1f s\n", iteration,
                     cur.size(), move_phi, best_phi, Since(t0));
    }
    if (best_phi > kWithin) {
      ++attempt;
      continue;
    }
    // Φ = 0 was reached by the last move (or the drop): cur is within budget.
    feasible = cur;
    attempt = 0;
    r.positions.clear();
    for (int p : cur) r.positions.push_back(grid.key[size_t(p)]);
    std::sort(r.positions.begin(), r.positions.end());
    if (Debug())
      std::fprintf(stderr, "joint exchange: within budget on %zu positions, %.1f s\n", cur.size(), Since(t0));
  }
  r.iterations = iteration;
  r.lp_solves = lps.solves();
  r.seconds = Since(t0);
  r.status = timed_out ? "time limit" : "stalled";
  return r;
}

}  // namespace standcal::estimator
