// The joint plan: see joint_plan.hpp for the method.
#include "standcal/estimator/joint_plan.hpp"

#include <CbcModel.hpp>
#include <CbcSolver.hpp>
#include <ClpSimplex.hpp>
#include <CoinPackedMatrix.hpp>
#include <OsiClpSolverInterface.hpp>

#include <fmt/format.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <unordered_map>

#include "joint_exchange.hpp"
#include "position_lp.hpp"
#include "solvers.hpp"

namespace standcal::estimator {

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
bool Debug() {
  static const bool d = std::getenv("STANDCAL_JOINT_DEBUG") != nullptr;
  return d;
}
// Debug: a stage boundary with the process CPU time and the wall time since t0.
void Mark(const char* what, Clock::time_point t0) {
  if (Debug())
    std::fprintf(stderr, "joint: [%.2f s cpu, %.2f s wall] %s\n", double(std::clock()) / CLOCKS_PER_SEC, Since(t0),
                 what);
}

// Relative slack accepted as "at the optimum" (tolerance 0).
constexpr double kExactSlack = 1e-6;

// One target's feasibility model over the pool: min Σ w over signed columns
// s·f̄_j (w ≥ 0) with Σ w s f̄ = a. A column's sign is the one its dual
// product allows (1 − s·f̄_jᵀλ̂ ≤ pool slack), so at tolerance 0 every column
// is tight and Σ w = aᵀλ̂ = the optimum for any feasible w; at tolerance > 0
// the objective is Σ|w| and is compared with the budget (1 + tol)·opt.
// Removing a position: PositionLp (position_lp.hpp).
struct TargetModel : internal::PositionLp {
  double budget = 0;
  // Row 18 is the budget Σ w ≤ B, so feasibility is all that is asked; the
  // objective only steers which vertex (which positions) the target uses.
};

class JointSolver {
 public:
  // Wide pool (sampling, lower bound): positions by popularity up to this many
  // (a quarter at tolerance > 0, where far more columns per position qualify).
  static constexpr long kWidePoolPositions = 40000;
  static constexpr int kSampleRounds = 40;
  // Reweighted LP relaxations at tolerance > 0 (runs, rounds per run).
  static constexpr int kReweightRuns = 8;
  static constexpr int kReweightRounds = 10;
  // The quick search's relaxation at tolerance > 0 (runs, rounds per run):
  // its supports only start the whole-grid exchange, whose descent does the
  // rest (docs/estimator.md §Quick search).
  static constexpr int kQuickReweightRuns = 2;
  static constexpr int kQuickReweightRounds = 5;
  // Core targets of the exact stage at tolerance 0: at most this many tight
  // candidates (paper grid: 13 targets with 54–3727; the other 5 have 63,000).
  static constexpr long kCoreTightSet = 10000;
  static constexpr long kCoreTotal = 60000;  // tight candidates of all core targets together
  JointSolver(const AdmissibleSet& set, const std::vector<TargetSolution>& own, const JointOptions& o)
      : set_(set), own_(own), o_(o) {
    const double tol = std::max(o.tolerance, 0.0);
    for (const auto& s : own) budget_.push_back(s.guaranteed_error * (1 + tol) * (1 + kExactSlack));
  }

  // The pool: every target's own optimal support (so the pool is feasible),
  // every tight position of the targets with small tight sets (so the lower
  // bound below is over their whole tight sets), and the positions that are
  // tight for the most targets, down to the popularity at which the pool
  // would exceed kMaxPoolPositions.
  void BuildPool(long max_positions) {
    slack_ = o_.pool_slack >= 0  ? o_.pool_slack
             : o_.tolerance <= 0 ? kTightSlack
                                 : std::max(2 * o_.tolerance, kTightSlack);
    const int K = int(own_.size());
    const size_t N = set_.candidates.size();
    const int nb = set_.grid.beta.Count();
    // Normalise each dual to feasibility: max_j |f̄_jᵀλ| = 1.
    std::vector<Vector18> lambda(K);
    for (int k = 0; k < K; ++k) lambda[k] = own_[k].dual;
    std::vector<double> maxabs(K, 0.0);
    for (size_t j = 0; j < N; ++j) {
      const Vector18 f = set_.RegressorOf(set_.candidates[j]);
      for (int k = 0; k < K; ++k) maxabs[k] = std::max(maxabs[k], std::abs(f.dot(lambda[k])));
    }
    for (int k = 0; k < K; ++k)
      if (maxabs[k] > 0) lambda[k] /= maxabs[k];
    auto key_of = [&](const Candidate& c) { return long(c.alpha_index) * nb + c.beta_index; };
    // Dual products of every candidate with every target (float: only the
    // slack test uses them), popularity of each position (targets tight there).
    dots_.assign(size_t(K) * N, 0.0f);
    tight_mask_.clear();
    tight_count_.assign(K, 0);
    for (size_t j = 0; j < N; ++j) {
      const Vector18 f = set_.RegressorOf(set_.candidates[j]);
      for (int k = 0; k < K; ++k) {
        const double d = f.dot(lambda[k]);
        dots_[size_t(k) * N + j] = float(d);
        // Popularity counts exactly tight targets also at tolerance > 0
        // (counting within the pool slack was tried: 19 instead of 15 at 0.05).
        if (1.0 - std::abs(d) <= kTightSlack) {
          tight_mask_[key_of(set_.candidates[j])] |= 1u << k;
          ++tight_count_[k];
        }
      }
    }
    std::map<long, int> id;  // ordered: deterministic pool order
    auto add = [&](long key) { id.emplace(key, 0); };
    (void)key_of;
    for (int k = 0; k < K; ++k)
      for (const auto& w : own_[k].weights)
        add(std::llround((w.alpha_deg - set_.grid.alpha.start_deg) / set_.grid.alpha.step_deg) * nb +
            std::llround((w.beta_deg - set_.grid.beta.start_deg) / set_.grid.beta.step_deg));
    if (Debug()) {
      std::fprintf(stderr, "joint: tight candidates per target:");
      for (int k = 0; k < K; ++k) std::fprintf(stderr, " %ld", tight_count_[k]);
      std::fprintf(stderr, "\n");
    }
    small_targets_.clear();
    for (int k = 0; k < K; ++k)
      if (tight_count_[k] <= kSmallTightSet) small_targets_.push_back(k);
    for (const auto& [key, mask] : tight_mask_) {
      bool small = false;
      for (int k : small_targets_) small = small || (mask >> k & 1u);
      if (small) add(key);
    }
    std::vector<int> by_popularity(K + 1, 0);
    for (const auto& [key, mask] : tight_mask_) ++by_popularity[__builtin_popcount(mask)];
    min_popularity_ = K + 1;
    for (long total = long(id.size()); min_popularity_ > 1; --min_popularity_) {
      total += by_popularity[min_popularity_ - 1];
      if (total > max_positions) break;
    }
    for (const auto& [key, mask] : tight_mask_)
      if (__builtin_popcount(mask) >= min_popularity_) add(key);
    std::vector<long> keys;
    for (const auto& [key, v] : id) keys.push_back(key);
    BuildModels(keys);
  }

  // One feasibility model per target over the columns at `keys` (sorted).
  void BuildModels(const std::vector<long>& keys) {
    const int K = int(own_.size());
    const size_t N = set_.candidates.size();
    const int nb = set_.grid.beta.Count();
    auto key_of = [&](const Candidate& c) { return long(c.alpha_index) * nb + c.beta_index; };
    std::unordered_map<long, int> id;
    keys_ = keys;
    popularity_.clear();
    for (long key : keys_) {
      id.emplace(key, int(popularity_.size()));
      auto it = tight_mask_.find(key);
      popularity_.push_back(it == tight_mask_.end() ? 0 : __builtin_popcount(it->second));
    }
    const int P = int(keys_.size());
    models_ = std::vector<TargetModel>(K);
    columns_ = 0;
    for (int k = 0; k < K; ++k) {
      TargetModel& m = models_[k];
      m.budget = budget_[k];
      m.columns_at.assign(P, {});
      std::vector<int> rows, cols;
      std::vector<double> vals;
      for (size_t j = 0; j < N; ++j) {
        const auto it = id.find(key_of(set_.candidates[j]));
        if (it == id.end()) continue;
        const double d = dots_[size_t(k) * N + j];
        for (const double sign : {1.0, -1.0}) {
          if (1.0 - sign * d > slack_) continue;
          const int c = int(m.position.size());
          m.position.push_back(it->second);
          m.columns_at[it->second].push_back(c);
          const Vector18 f = set_.RegressorOf(set_.candidates[j]);
          for (int i = 0; i < kNumParameters; ++i)
            if (f(i) != 0.0) {
              rows.push_back(i);
              cols.push_back(c);
              vals.push_back(sign * f(i));
            }
        }
      }
      const int n = int(m.position.size());
      columns_ += n;
      for (int c = 0; c < n; ++c) {
        rows.push_back(kNumParameters);
        cols.push_back(c);
        vals.push_back(1.0);
      }
      CoinPackedMatrix matrix(true, rows.data(), cols.data(), vals.data(), CoinBigIndex(vals.size()));
      matrix.setDimensions(kNumParameters + 1, n);
      std::vector<double> lo(n, 0.0), up(n, COIN_DBL_MAX), cost(n, 1.0);
      std::vector<double> rlo(own_[k].target.a.data(), own_[k].target.a.data() + kNumParameters);
      std::vector<double> rup = rlo;
      rlo.push_back(-COIN_DBL_MAX);
      rup.push_back(m.budget);
      m.lp.setLogLevel(0);
      m.lp.loadProblem(matrix, lo.data(), up.data(), cost.data(), rlo.data(), rup.data());
      m.lp.scaling(0);  // see clp_solver.cpp: scaled Clp misreported optimality here
      m.lp.dual();
    }
    if (Debug()) {
      std::fprintf(stderr, "joint: slack %g, pool %d positions (popularity >= %d), %ld columns:", slack_, P,
                   min_popularity_, columns_);
      for (int k = 0; k < K; ++k) std::fprintf(stderr, " %zu", models_[k].position.size());
      std::fprintf(stderr, "\n");
    }
  }

  // Positions of random-cost optimal vertices: each target's LP over the
  // current pool with costs that favour popular positions, randomised per
  // round; plus every own optimal support. A smaller pool of positions that
  // some target can really use at its optimum, on which greedy removal
  // does better than on the popularity-ranked pool (paper grid: 27–28 vs 30).
  std::vector<long> SamplePositions(int rounds, std::mt19937& rng) {
    const int P = int(keys_.size());
    const int nb = set_.grid.beta.Count();
    std::vector<char> used(P, 0);
    std::unordered_map<long, int> id;
    for (int p = 0; p < P; ++p) id.emplace(keys_[p], p);
    for (const auto& o : own_)
      for (const auto& w : o.weights) {
        const long key = std::llround((w.alpha_deg - set_.grid.alpha.start_deg) / set_.grid.alpha.step_deg) * nb +
                         std::llround((w.beta_deg - set_.grid.beta.start_deg) / set_.grid.beta.step_deg);
        if (auto it = id.find(key); it != id.end()) used[it->second] = 1;
      }
    std::uniform_real_distribution<double> noise(0.5, 1.5);
    std::vector<double> position_cost(P);
    for (int r = 0; r < rounds; ++r) {
      for (int p = 0; p < P; ++p) position_cost[p] = noise(rng) / std::pow(1.0 + popularity_[p], 2.0);
      for (auto& m : models_) {
        for (size_t c = 0; c < m.position.size(); ++c)
          m.lp.setObjectiveCoefficient(int(c), position_cost[m.position[c]]);
        m.lp.dual();
        if (!m.Ok()) continue;
        const double* x = m.lp.primalColumnSolution();
        for (size_t c = 0; c < m.position.size(); ++c)
          if (x[c] > 1e-12) used[m.position[c]] = 1;
      }
    }
    std::vector<long> out;
    for (int p = 0; p < P; ++p)
      if (used[p]) out.push_back(keys_[p]);
    return out;
  }

  // Every target feasible with all pool positions enabled?
  bool PoolFeasible() {
    for (auto& m : models_) {
      for (size_t p = 0; p < m.columns_at.size(); ++p) m.SetPosition(int(p), true);
      m.lp.dual();
      if (!m.Ok()) return false;
    }
    return true;
  }

  // Greedy removal from the whole pool in the given order: a position goes
  // when every target whose current solution uses it stays within budget
  // without it (warm-started re-solves; targets that do not use it are
  // unaffected). The result is minimal: no single position can be removed.
  std::vector<int> GreedyRemoval(const std::vector<int>& order) {
    const int P = int(keys_.size());
    SetActive(std::vector<char>(P, 1));
    std::vector<char> in(P, 1);
    for (int p : order)
      if (TryRemove(p)) in[p] = 0;
    return Members(in);
  }

  // Exactly the positions with in[p] enabled, every model re-solved.
  void SetActive(const std::vector<char>& in) {
    for (auto& m : models_) {
      for (size_t p = 0; p < in.size(); ++p) m.SetPosition(int(p), in[p] != 0);
      m.lp.dual();
    }
  }

  // Drops position p if every target whose current solution uses it stays
  // within budget without it (warm-started re-solves); else restores it.
  bool TryRemove(int p) {
    std::vector<int> affected;
    for (int k = 0; k < int(models_.size()); ++k)
      if (models_[k].Uses(p)) affected.push_back(k);
    size_t done = 0;
    bool removable = true;
    for (int k : affected) {
      models_[k].SetPosition(p, false);
      models_[k].lp.dual();
      ++checks_;
      ++done;
      if (!models_[k].Ok()) {
        removable = false;
        break;
      }
    }
    if (removable) {
      for (auto& m : models_) m.SetPosition(p, false);
      return true;
    }
    for (size_t i = 0; i < done; ++i) {
      models_[affected[i]].SetPosition(p, true);
      models_[affected[i]].lp.dual();
      ++checks_;
    }
    return false;
  }

  // A set made minimal: each position dropped if every target stays within
  // budget without it (a time-limited MILP's incumbent need not be minimal).
  std::vector<int> Minimal(const std::vector<int>& ids) {
    std::vector<char> in(keys_.size(), 0);
    for (int p : ids) in[p] = 1;
    SetActive(in);
    for (int p : ids)
      if (TryRemove(p)) in[p] = 0;
    return Members(in);
  }

  static std::vector<int> Members(const std::vector<char>& in) {
    std::vector<int> out;
    for (int p = 0; p < int(in.size()); ++p)
      if (in[p]) out.push_back(p);
    return out;
  }

  // Plateau local search from a minimal set: swap a chosen position p for an
  // unchosen q when every target stays within budget (a move between
  // feasible sets of the same size), then try to drop each chosen position.
  // Keeps the smallest set seen.
  std::vector<int> LocalSearch(std::vector<int> best, int iterations, std::mt19937& rng) {
    const int P = int(keys_.size());
    std::vector<char> in(P, 0);
    for (int p : best) in[p] = 1;
    SetActive(in);
    std::vector<int> cur = best;
    std::vector<int> outside;

    for (int it = 0; it < iterations && cur.size() > 1; ++it) {
      outside.clear();
      for (int q = 0; q < P; ++q)
        if (!in[q]) outside.push_back(q);
      if (outside.empty()) break;
      const int p = cur[std::uniform_int_distribution<size_t>(0, cur.size() - 1)(rng)];
      const int q = outside[std::uniform_int_distribution<size_t>(0, outside.size() - 1)(rng)];
      for (auto& m : models_) m.SetPosition(q, true);  // adding a position never hurts
      in[q] = 1;
      if (!TryRemove(p)) {
        // Back to the set before the move: q goes again (always possible).
        if (!TryRemove(q)) {
          SetActive(in);  // cannot happen in exact arithmetic; stay consistent
          cur = Members(in);
          continue;
        }
        in[q] = 0;
        continue;
      }
      in[p] = 0;
      std::vector<int> order = Members(in);
      std::shuffle(order.begin(), order.end(), rng);
      for (int r : order)
        if (TryRemove(r)) in[r] = 0;
      cur = Members(in);
      if (cur.size() < best.size()) {
        best = cur;
        if (Debug()) std::fprintf(stderr, "joint: local search %d: %zu positions\n", it, best.size());
      }
    }
    return best;
  }

  // Randomised greedy removal, restarted: even restarts try the least popular
  // positions first (random among equals), odd ones a uniformly random order.
  // Every set found joins found() (keys).
  std::vector<int> Search(int restarts, std::mt19937& rng) {
    const int P = int(keys_.size());
    std::vector<int> best;
    for (int r = 0; r < std::max(restarts, 1); ++r) {
      std::vector<int> order(P);
      std::iota(order.begin(), order.end(), 0);
      std::shuffle(order.begin(), order.end(), rng);
      if (r % 2 == 0)
        std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return popularity_[a] < popularity_[b]; });
      // Costs steer each target's vertex towards popular positions (the ones
      // other targets can share), randomised so restarts differ.
      std::uniform_real_distribution<double> noise(0.5, 1.5);
      std::vector<double> position_cost(P);
      for (int p = 0; p < P; ++p) position_cost[p] = noise(rng) / (1.0 + popularity_[p]);
      for (auto& m : models_)
        for (size_t c = 0; c < m.position.size(); ++c)
          m.lp.setObjectiveCoefficient(int(c), position_cost[m.position[c]]);
      std::vector<int> found = GreedyRemoval(order);
      for (int p : found) found_.insert(keys_[p]);
      if (Debug() && r < 4) std::fprintf(stderr, "joint: restart %d: %zu positions\n", r, found.size());
      if (best.empty() || found.size() < best.size()) best = std::move(found);
    }
    return best;
  }

  // Largest weight each column can carry in a within-budget solution of its
  // target with every pool position enabled (one primal simplex per column,
  // warm-started): the tightest big-M for the linking rows w_c ≤ u_c t_p.
  // With B_k instead (the previous formulation) the LP relaxation is worth
  // about one position and Cbc needed 43 minutes for a bound of 17 over six
  // targets; with u_c the relaxation is 25.9 against the optimum 27 (paper
  // grid, tolerance 0) and both MILPs of the exact stage finish in seconds.
  // A screening pass first finds the columns that can carry weight at all
  // (a third of them on the paper grid); the others get u_c = 0 and leave
  // the MILP. Targets outside `mask` keep u_c = B_k on the capable columns.
  std::vector<std::vector<double>> ColumnBounds(uint32_t mask) {
    SetActive(std::vector<char>(keys_.size(), 1));
    std::vector<std::vector<double>> u(models_.size());
    for (size_t k = 0; k < models_.size(); ++k) {
      TargetModel& m = models_[k];
      const int n = int(m.position.size());
      u[k].assign(n, 0.0);
      if (!m.Ok()) continue;
      const std::vector<double> saved(m.lp.objective(), m.lp.objective() + n);
      // Screening: maximise the total weight of the columns not yet seen
      // positive; a vertex has at most 19 positive columns, and when the
      // maximum is 0 the rest can carry nothing (most columns, typically).
      std::vector<char> open(n, 1);
      std::vector<int> capable;
      for (;;) {
        for (int c = 0; c < n; ++c) m.lp.setObjectiveCoefficient(c, open[c] ? -1.0 : 0.0);
        m.lp.primal();
        if (m.lp.status() != 0) {  // numerical trouble: keep every unscreened column
          for (int c = 0; c < n; ++c)
            if (open[c]) capable.push_back(c);
          break;
        }
        const double* x = m.lp.primalColumnSolution();
        int found = 0;
        for (int c = 0; c < n; ++c)
          if (open[c] && x[c] > 1e-9 * m.budget) {
            open[c] = 0;
            capable.push_back(c);
            ++found;
          }
        if (!found) break;
      }
      for (int c : capable) u[k][c] = m.budget;
      if (mask >> k & 1u) {
        for (int c = 0; c < n; ++c) m.lp.setObjectiveCoefficient(c, 0.0);
        for (int c : capable) {
          m.lp.setObjectiveCoefficient(c, -1.0);
          m.lp.primal();
          // Widened a little so Clp's tolerances never cut off a feasible set.
          if (m.lp.status() == 0)
            u[k][c] = std::min(m.budget, m.lp.primalColumnSolution()[c] * (1 + 1e-7) + 1e-12 * m.budget);
          m.lp.setObjectiveCoefficient(c, 0.0);
        }
      }
      for (int c = 0; c < n; ++c) m.lp.setObjectiveCoefficient(c, saved[c]);
      m.lp.dual();
    }
    return u;
  }

  struct MilpResult {
    std::vector<int> positions;  // best set found below the cutoff (empty: none)
    double bound = 0;            // no set of the masked targets on the pool is smaller
    bool complete = false;       // search complete: bound is exact on the pool
    std::string status;
  };

  // Exact MILP over the targets in `mask` on the current pool: binary t_p,
  // w ≥ 0 on each target's signed columns, Σ w s f̄ = a_k (18 rows), Σ w ≤ B_k,
  // w_c ≤ u_c t_p; minimise Σ t_p. Only sets smaller than `cutoff` count.
  struct MilpMatrix {
    CoinPackedMatrix matrix;
    std::vector<double> lo, up, cost, rlo, rup;
  };
  MilpMatrix BuildMilpMatrix(uint32_t mask, const std::vector<std::vector<double>>& u) const {
    const int P = int(keys_.size());
    int ncol = P;
    std::vector<int> rows, cols;
    std::vector<double> vals, rlo, rup;
    for (size_t k = 0; k < models_.size(); ++k) {
      if (!(mask >> k & 1u)) continue;
      const TargetModel& m = models_[k];
      const int r0 = int(rlo.size());
      for (int i = 0; i < kNumParameters; ++i) {
        rlo.push_back(own_[k].target.a(i));
        rup.push_back(own_[k].target.a(i));
      }
      const int budget_row = int(rlo.size());
      rlo.push_back(-COIN_DBL_MAX);
      rup.push_back(m.budget);
      const CoinPackedMatrix* a = m.lp.matrix();
      for (int c = 0; c < int(m.position.size()); ++c) {
        if (u[k][c] <= 0) continue;  // no within-budget solution uses it
        const int col = ncol++;
        const CoinBigIndex b = a->getVectorStarts()[c];
        for (int e = 0; e < a->getVectorLengths()[c]; ++e) {
          const int row = a->getIndices()[b + e];
          rows.push_back(row >= kNumParameters ? budget_row : r0 + row);
          cols.push_back(col);
          vals.push_back(a->getElements()[b + e]);
        }
        const int link = int(rlo.size());
        rlo.push_back(-COIN_DBL_MAX);
        rup.push_back(0.0);
        rows.insert(rows.end(), {link, link});
        cols.insert(cols.end(), {col, m.position[c]});
        vals.insert(vals.end(), {1.0, -u[k][c]});
      }
    }
    MilpMatrix mm;
    mm.matrix = CoinPackedMatrix(true, rows.data(), cols.data(), vals.data(), CoinBigIndex(vals.size()));
    mm.matrix.setDimensions(int(rlo.size()), ncol);
    mm.lo.assign(ncol, 0.0);
    mm.up.assign(ncol, COIN_DBL_MAX);
    mm.cost.assign(ncol, 0.0);
    for (int p = 0; p < P; ++p) mm.up[p] = mm.cost[p] = 1.0;
    mm.rlo = std::move(rlo);
    mm.rup = std::move(rup);
    return mm;
  }

  // Iteratively reweighted LP relaxation of the MILP (weights 1/(t_p + ε),
  // the usual log-sum surrogate of the number of positions): the positions
  // with t_p > 0 in any of the last rounds, most weight first.
  std::vector<std::vector<int>> ReweightedSupports(uint32_t mask, const std::vector<std::vector<double>>& u, int runs,
                                                   int rounds, std::mt19937& rng, double* relaxation = nullptr) {
    const int P = int(keys_.size());
    MilpMatrix mm = BuildMilpMatrix(mask, u);
    ClpSimplex lp;
    lp.setLogLevel(0);
    lp.loadProblem(mm.matrix, mm.lo.data(), mm.up.data(), mm.cost.data(), mm.rlo.data(), mm.rup.data());
    std::vector<double> t(P, 0.0);
    std::uniform_real_distribution<double> noise(0.5, 1.5);
    std::vector<std::vector<int>> out;
    for (int run = 0; run < runs; ++run) {
      for (int r = 0; r < rounds; ++r) {
        // Run 0 starts from the plain relaxation (its value bounds the
        // MILP); later runs from random costs, so their supports differ.
        for (int p = 0; p < P; ++p)
          lp.setObjectiveCoefficient(p, r > 0 ? 1.0 / (t[p] + 1e-3) : run == 0 ? 1.0 : noise(rng));
        lp.primal();
        if (lp.status() != 0) return out;
        if (run == 0 && r == 0 && relaxation) *relaxation = lp.objectiveValue();
        std::copy(lp.primalColumnSolution(), lp.primalColumnSolution() + P, t.begin());
      }
      out.emplace_back();
      for (int p = 0; p < P; ++p)
        if (t[p] > 1e-7) out.back().push_back(p);
      if (Debug())
        std::fprintf(stderr, "joint: reweighted LP run %d: %zu positions with t > 0\n", run, out.back().size());
    }
    return out;
  }

  MilpResult Milp(uint32_t mask, const std::vector<std::vector<double>>& u, double cutoff, double seconds) {
    const int P = int(keys_.size());
    MilpMatrix mm = BuildMilpMatrix(mask, u);
    OsiClpSolverInterface si;
    si.messageHandler()->setLogLevel(0);
    si.loadProblem(mm.matrix, mm.lo.data(), mm.up.data(), mm.cost.data(), mm.rlo.data(), mm.rup.data());
    for (int p = 0; p < P; ++p) si.setInteger(p);
    CbcModel model(si);
    CbcMain0(model);
    model.setLogLevel(0);
    model.messageHandler()->setLogLevel(0);
    const std::string sec = std::to_string(std::max(1.0, seconds));
    const std::string cut = std::to_string(cutoff);
    // -increment 1: the objective counts positions, so a new incumbent must
    // be better by a whole position.
    const char* argv[] = {"standcal",   "-log", "0",        "-sec", sec.c_str(), "-cutoff", cut.c_str(),
                          "-increment", "1",    "-threads", "0",    "-solve",    "-quit"};
    CbcMain1(int(sizeof argv / sizeof *argv), argv, model);
    MilpResult r;
    r.complete = model.isProvenOptimal() || model.isProvenInfeasible() ||
                 (!model.isSecondsLimitReached() && !model.isNodeLimitReached() && model.status() == 0);
    r.status = r.complete ? "search complete" : model.isSecondsLimitReached() ? "time limit" : "stopped";
    if (const double* x = model.bestSolution(); x && model.getObjValue() < cutoff)
      for (int p = 0; p < P; ++p)
        if (x[p] > 0.5) r.positions.push_back(p);
    // Complete with no set below the cutoff: the cutoff itself bounds.
    r.bound = r.complete ? (r.positions.empty() ? cutoff : double(r.positions.size()))
                         : std::max(0.0, model.getBestPossibleObjValue());
    if (Debug())
      std::fprintf(stderr,
                   "joint: MILP over %d targets, %d positions, %d columns, cutoff %g: %s, bound %g, found %zu\n",
                   __builtin_popcount(mask), P, mm.matrix.getNumCols() - P, cutoff, r.status.c_str(), r.bound,
                   r.positions.size());
    return r;
  }

  // Every position tight for a target in `mask`, plus `extra`.
  std::vector<long> TightPositions(uint32_t mask, const std::vector<long>& extra) const {
    std::set<long> out(extra.begin(), extra.end());
    for (const auto& [key, m] : tight_mask_)
      if (m & mask) out.insert(key);
    return {out.begin(), out.end()};
  }
  // Targets with at most `max_tight` tight candidates (bit k), smallest
  // first while their tight candidates total at most `max_total` (a finer
  // grid has larger tight sets; past the cap the exact stage would not fit).
  uint32_t SmallTargets(long max_tight, long max_total) const {
    std::vector<int> order(own_.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return tight_count_[a] < tight_count_[b]; });
    uint32_t mask = 0;
    long total = 0;
    for (int k : order) {
      if (tight_count_[k] > max_tight || total + tight_count_[k] > max_total) break;
      total += tight_count_[k];
      mask |= 1u << k;
    }
    return mask;
  }
  std::vector<long> KeysOf(const std::vector<int>& ids) const {
    std::vector<long> out;
    for (int p : ids) out.push_back(keys_[p]);
    return out;
  }
  std::vector<int> IdsOf(const std::vector<long>& keys) const {
    std::vector<int> out;
    for (long key : keys) out.push_back(int(std::lower_bound(keys_.begin(), keys_.end(), key) - keys_.begin()));
    return out;
  }
  const std::vector<long>& keys() const { return keys_; }
  // The positions of every set the greedy restarts found (keys, sorted).
  const std::set<long>& found() const { return found_; }

  std::vector<std::pair<int, int>> PointsOfKeys(const std::vector<long>& keys) const {
    const int nb = set_.grid.beta.Count();
    std::vector<std::pair<int, int>> out;
    for (long key : keys) out.push_back({int(key / nb), int(key % nb)});
    return out;
  }

  int pool_positions() const { return int(keys_.size()); }
  long pool_columns() const { return columns_; }
  long checks() const { return checks_; }

 private:
  const AdmissibleSet& set_;
  const std::vector<TargetSolution>& own_;
  JointOptions o_;
  std::vector<double> budget_;
  double slack_ = 0;
  std::vector<float> dots_;
  std::vector<long> tight_count_;
  std::unordered_map<long, uint32_t> tight_mask_;  // position → targets tight there (bit k)
  std::vector<int> small_targets_;
  int min_popularity_ = 0;
  std::vector<long> keys_;       // pool position → α index · nβ + β index
  std::vector<int> popularity_;  // pool position → targets tight there
  std::vector<TargetModel> models_;
  std::set<long> found_;  // positions of the greedy restarts' sets
  long columns_ = 0;
  long checks_ = 0;
  // Tight: relative dual slack below which a candidate counts as at the optimum.
  static constexpr double kTightSlack = 1e-7;
  // Targets with at most this many tight candidates have their whole tight set in the pool.
  static constexpr long kSmallTightSet = 1000;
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

std::string ResolveOnPoints(const AdmissibleSet& set, const std::vector<TargetSolution>& own,
                            const std::vector<std::pair<int, int>>& points, double tolerance,
                            const SolverOptions& solver, std::vector<TargetSolution>& out) {
  SolverOptions clp = solver;
  clp.kind = SolverKind::kClp;
  std::vector<Target> targets;
  for (const auto& s : own) targets.push_back(s.target);
  const AdmissibleSet sub = RestrictToPoints(set, points);
  out = MakeSolver(clp)->SolveAll(sub, targets);
  // Clp works to its own tolerances (1e-7): on a few small sets its dual
  // leaves a certificate gap between 1e-9 and 1e-6 although its optimum is
  // right; and where the polishing of its weights on their support fails
  // (an ill-conditioned basis) they keep its feasibility error, up to 1e-7,
  // while plan.yaml promises estimators unbiased to 1e-8. Such a target is
  // solved again by the fast solver on the same candidates (its simplex
  // works to 1e-13) and must pass the same test: status optimal only with a
  // dual certificate within 1e-9 (and, there, a residual below 1e-8).
  constexpr double kResidual = 1e-8;
  std::vector<size_t> again;
  for (size_t k = 0; k < out.size(); ++k)
    if (out[k].status == SolveStatus::kFailed ||
        (out[k].status == SolveStatus::kOptimal && !(out[k].max_residual < kResidual)))
      again.push_back(k);
  if (!again.empty()) {
    SolverOptions fast = solver;
    fast.kind = SolverKind::kFast;
    std::vector<Target> retry;
    for (size_t k : again) retry.push_back(targets[k]);
    const std::vector<TargetSolution> second = MakeSolver(fast)->SolveAll(sub, retry);
    for (size_t q = 0; q < again.size() && q < second.size(); ++q)
      if (second[q].status == SolveStatus::kOptimal && second[q].max_residual < kResidual) {
        const std::string residual = fmt::format("weights unbiased to {:.1e} only; ", out[again[q]].max_residual);
        const std::string why =
            (out[again[q]].status == SolveStatus::kOptimal ? residual : std::string()) + out[again[q]].message;
        out[again[q]] = second[q];
        out[again[q]].message = "Clp: " + why + "; re-solved: " + second[q].message;
      }
  }
  std::string bad;
  for (size_t k = 0; k < own.size(); ++k)
    if (k >= out.size() || out[k].status != SolveStatus::kOptimal ||
        out[k].guaranteed_error / own[k].guaranteed_error > (1 + std::max(tolerance, 0.0)) * (1 + kExactSlack) + 1e-9) {
      bad += (bad.empty() ? "" : ", ") + own[k].target.name;
      if (Debug() && k < out.size())
        std::fprintf(stderr, "joint: re-solve of %s on %zu positions: %s, ratio %.9f, %s\n", own[k].target.name.c_str(),
                     points.size(), ToString(out[k].status), out[k].guaranteed_error / own[k].guaranteed_error,
                     out[k].message.c_str());
    }
  return bad;
}

std::vector<JointTargetReport> CompareWithOwn(const std::vector<TargetSolution>& own,
                                              const std::vector<TargetSolution>& joint) {
  std::vector<JointTargetReport> out;
  for (size_t k = 0; k < own.size() && k < joint.size(); ++k) {
    JointTargetReport t;
    t.name = own[k].target.name;
    t.own_optimum = own[k].guaranteed_error;
    t.joint_error = joint[k].guaranteed_error;
    t.ratio = t.joint_error / t.own_optimum;
    out.push_back(t);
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
  std::mt19937 rng(20221);  // fixed seed: the same plan every time
  Mark("start", t0);
  js.BuildPool(joint.tolerance <= 0 ? JointSolver::kWidePoolPositions : JointSolver::kWidePoolPositions / 4);
  if (!js.PoolFeasible()) {
    r.message = "the candidate pool cannot keep every target within tolerance (raise plan.pool_slack)";
    return r;
  }
  // Whatever the tolerance, Σ w f̄ = a_k for every k needs the used regressors
  // to span every a_k, and a position gives at most 3 (one per group): at
  // least ⌈rank[a_1 … a_K] / 3⌉ positions (6 for the 18 targets of A1/A2).
  Eigen::Matrix<double, kNumParameters, Eigen::Dynamic> A(kNumParameters, int(own.size()));
  for (size_t k = 0; k < own.size(); ++k) A.col(int(k)) = own[k].target.a;
  r.report.rank_bound = (int(Eigen::FullPivLU<Eigen::MatrixXd>(A).rank()) + 2) / 3;
  Mark("wide pool built", t0);
  js.BuildModels(js.SamplePositions(JointSolver::kSampleRounds, rng));
  r.report.pool_positions = js.pool_positions();
  r.report.pool_columns = js.pool_columns();
  if (!js.PoolFeasible()) {
    r.message = "the sampled candidate pool cannot keep every target within tolerance";
    return r;
  }
  Mark("sampled pool built", t0);
  const std::vector<long> greedy_best = js.KeysOf(js.Search(joint.restarts, rng));
  r.report.heuristic_positions = int(greedy_best.size());
  Mark("greedy done", t0);
  const std::vector<long> searched =
      js.KeysOf(js.LocalSearch(js.IdsOf(greedy_best), joint.local_search_iterations, rng));
  Mark("local search done", t0);
  std::vector<long> best = searched;
  r.report.restarts = std::max(joint.restarts, 1);
  // Tolerance 0, thorough search: the exact stage over the core targets'
  // whole tight sets (a bound on the whole grid). The quick search takes the
  // reweighted-pool path of tolerance > 0 at every tolerance.
  r.report.pool_exact = joint.tolerance <= 0 && joint.pool_slack < 0 && joint.search == JointSearch::kThorough;

  // Quick search at tolerance > 0, when the whole-grid exchange runs: the
  // exchange starts from the reweighted relaxation's supports instead of a
  // MILP's set (below).
  const bool quick_tolerant = joint.search == JointSearch::kQuick && joint.tolerance > 0 &&
                              joint.exchange_time_limit_s > 0 && long(set.candidates.size()) <= kExchangeMaxCandidates;
  std::vector<std::vector<long>> exchange_starts;

  // Exact stage (Cbc, tight big-M: JointSolver::ColumnBounds).
  int lower_bound = r.report.rank_bound;
  const uint32_t all = joint.joint && own.size() < 32 ? (1u << own.size()) - 1 : 0;
  if (!(joint.milp_time_limit_s > 0 && all)) r.report.pool_exact = false;  // only the rank bound then
  // A set the MILP found below the cutoff, made minimal, becomes the best.
  auto adopt = [&](const JointSolver::MilpResult& m) {
    if (m.positions.empty()) return;
    best = js.KeysOf(js.Minimal(m.positions));
    r.report.milp_positions = int(best.size());
  };
  if (joint.milp_time_limit_s > 0 && all) {
    // Core targets (below); none on a grid so fine that every tight set is
    // large: then the pool path of tolerance > 0, its bound over the pool.
    const uint32_t core =
        r.report.pool_exact ? js.SmallTargets(JointSolver::kCoreTightSet, JointSolver::kCoreTotal) : 0;
    if (!core) r.report.pool_exact = false;
    if (r.report.pool_exact) {
      // Core targets: the ones with at most kCoreTightSet tight candidates.
      // On a pool holding their whole tight sets, (1) the MILP over every
      // target finds the smallest set there (or proves the heuristic's is);
      // (2) the MILP over the core targets alone bounds every plan on the
      // whole grid: only tight candidates carry weight at the optimum, and
      // dropping targets relaxes. If (1) is complete at s positions and (2)
      // shows the core targets need s − 1, then s is optimal on the whole
      // grid: a set of s − 1 would serve the core targets with all its
      // positions, so it would lie in the pool, where (1) found none.
      const double cutoff = double(best.size()) - 0.5;
      std::vector<long> keys = js.keys();
      keys.insert(keys.end(), best.begin(), best.end());
      std::sort(keys.begin(), keys.end());
      js.BuildModels(js.TightPositions(core, keys));
      Mark("core pool built", t0);
      const auto u = js.ColumnBounds(all);
      Mark("column bounds done", t0);
      const auto every = js.Milp(all, u, cutoff, joint.milp_time_limit_s);
      adopt(every);
      const int s = int(best.size());
      // (2) asks only whether the core targets fit in s − 2 (cutoff s − 1.5).
      Mark("every-target MILP done", t0);
      const auto lb = js.Milp(core, u, s - 1.5, joint.milp_time_limit_s);
      Mark("core MILP done", t0);
      const int core_bound = lb.complete && lb.positions.empty() ? s - 1 : int(std::ceil(lb.bound - 1e-6));
      for (int k = 0; k < int(own.size()); ++k)
        if (core >> k & 1u) r.report.lower_bound_targets.push_back(own[k].target.name);
      lower_bound = std::max(lower_bound, every.complete && core_bound >= s - 1 ? s : core_bound);
      r.report.milp_status = "every target on the core pool: " + every.status + "; core targets: " + lb.status;
    } else if (quick_tolerant) {
      // Quick search, tolerance > 0 (docs/estimator.md §Quick search): the
      // reweighted relaxation over a small pool — the positions of the greedy
      // restarts' sets and of the own optimal supports, about 300 on the 1°
      // grid against 900–1000 in the sampled pool — gives the whole-grid
      // exchange its starts, each run's support. No MILP: on the supports it
      // took seconds each and mostly hit its time limit, while the exchange's
      // descent from a support (with every column of its positions, not only
      // the pool's) reaches the same sizes in a fraction of a second.
      std::vector<long> keys(js.found().begin(), js.found().end());
      keys.insert(keys.end(), best.begin(), best.end());
      for (const auto& s : own)
        for (const auto& w : s.weights)
          keys.push_back(std::llround((w.alpha_deg - set.grid.alpha.start_deg) / set.grid.alpha.step_deg) *
                             set.grid.beta.Count() +
                         std::llround((w.beta_deg - set.grid.beta.start_deg) / set.grid.beta.step_deg));
      std::sort(keys.begin(), keys.end());
      keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
      js.BuildModels(keys);
      Mark("relaxation pool built", t0);
      double relaxation = 0;
      if (js.PoolFeasible()) {
        const auto u = js.ColumnBounds(all);
        Mark("column bounds on the relaxation pool done", t0);
        for (const auto& s : js.ReweightedSupports(all, u, JointSolver::kQuickReweightRuns,
                                                   JointSolver::kQuickReweightRounds, rng, &relaxation))
          exchange_starts.push_back(js.KeysOf(s));
      }
      Mark("reweighted relaxations done", t0);
      // The relaxation bounds sets inside this small pool only, with the
      // pool's columns: no bound on the plan, so the lower bound stays the
      // rank bound; its value is reported.
      r.report.milp_status = fmt::format(
          "LP relaxation {:.2f} over the greedy sets' pool ({} positions), not a bound on the grid; its {} "
          "reweighted supports start the whole-grid exchange (quick search: no MILP)",
          relaxation, keys.size(), exchange_starts.size());
    } else {
      // Tolerance > 0: far more columns can carry weight and Cbc on the
      // whole sampled pool stalls (LP bound 8.2 against 15 after 60 s on
      // the paper grid at 0.05). So: the LP relaxation bounds (over the
      // pool only: columns beyond the pool slack are left out), and each
      // of kReweightRuns reweighted relaxations picks a small pool (its
      // support, 20–30 positions, plus the best set) on which the MILP is
      // exact within seconds.
      const auto u = js.ColumnBounds(all);
      Mark("column bounds on the sampled pool done", t0);
      double relaxation = 0;
      std::vector<std::vector<long>> supports;
      for (const auto& s :
           js.ReweightedSupports(all, u, JointSolver::kReweightRuns, JointSolver::kReweightRounds, rng, &relaxation))
        supports.push_back(js.KeysOf(s));
      lower_bound = std::max(lower_bound, int(std::ceil(relaxation - 1e-6)));
      Mark("reweighted relaxations done", t0);
      int complete = 0;
      for (const auto& support : supports) {
        std::vector<long> keys = support;
        keys.insert(keys.end(), best.begin(), best.end());
        std::sort(keys.begin(), keys.end());
        keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
        js.BuildModels(keys);
        const auto m = js.Milp(all, js.ColumnBounds(all), double(best.size()) - 0.5,
                               joint.milp_time_limit_s / double(supports.size()));
        Mark("a reweighted pool's MILP done", t0);
        complete += m.complete;
        adopt(m);
      }
      for (const auto& s : own) r.report.lower_bound_targets.push_back(s.target.name);
      r.report.milp_status = "LP relaxation over the pool; MILP on " + std::to_string(supports.size()) +
                             " reweighted pools, " + std::to_string(complete) + " complete";
    }
  }

  // Whole-grid exchange (tolerance > 0): the pool stages only see positions
  // tight for some target; a smaller plan may need others.
  Mark("exact stage done", t0);
  const std::vector<long> before_exchange = best;
  if (joint.tolerance > 0 && joint.exchange_time_limit_s > 0) {
    std::vector<Vector18> a;
    std::vector<double> budget;
    for (const auto& s : own) {
      a.push_back(s.target.a);
      budget.push_back(s.guaranteed_error * (1 + joint.tolerance));  // no kExactSlack: margin for the re-solve
    }
    exchange_starts.push_back(best);
    const ExchangeResult x =
        WholeGridExchange(set, a, budget, exchange_starts, joint.exchange_time_limit_s, joint.exchange_max_moves);
    if (Debug())
      std::fprintf(stderr, "joint: exchange %s: %zu positions, %d moves, %ld LPs (%ld failed), %.1f s\n",
                   x.status.c_str(), x.positions.size(), x.iterations, x.lp_solves, x.lp_failures, x.seconds);
    const std::string status =
        fmt::format("{} after {} moves, {} subset LPs, {:.1f} s; {} of {} starts within budget", x.status, x.iterations,
                    x.lp_solves, x.seconds, x.starts, exchange_starts.size());
    r.report.exchange_status = x.status == "skipped" ? "skipped: more than " + std::to_string(kExchangeMaxCandidates) +
                                                           " admissible candidates"
                                                     : status;
    if (x.positions.size() < best.size()) {
      best = x.positions;
      r.report.exchange_positions = int(best.size());
    }
  }

  // Re-solve every target on exactly the chosen positions (Clp, certified).
  // The search's LPs use Clp's feasibility tolerances; should the certified
  // re-solve disagree, fall back to the greedy set, then to the union of the
  // own optimal supports (always within tolerance), and say so.
  auto resolve = [&](const std::vector<std::pair<int, int>>& points, std::vector<TargetSolution>& out) {
    return ResolveOnPoints(set, own, points, joint.tolerance, solver, out);
  };
  std::vector<std::pair<int, int>> own_points;
  for (const auto& s : own)
    for (const auto& w : s.weights)
      own_points.push_back({int(std::llround((w.alpha_deg - set.grid.alpha.start_deg) / set.grid.alpha.step_deg)),
                            int(std::llround((w.beta_deg - set.grid.beta.start_deg) / set.grid.beta.step_deg))});
  // Fallbacks, each weaker: the local search's set, the best greedy set,
  // the union of the own optimal supports (always within tolerance).
  Mark("search done", t0);
  std::string bad = resolve(js.PointsOfKeys(best), r.targets);
  int chosen_count = int(best.size());
  if (!bad.empty()) {
    r.message = "the certified re-solve refused the searched set (" + bad + ")";
    for (const auto* fallback : {&before_exchange, &searched, &greedy_best}) {
      bad = resolve(js.PointsOfKeys(*fallback), r.targets);
      chosen_count = int(fallback->size());
      if (bad.empty()) break;
    }
    if (!bad.empty()) {
      bad = resolve(own_points, r.targets);
      std::sort(own_points.begin(), own_points.end());
      chosen_count = int(std::unique(own_points.begin(), own_points.end()) - own_points.begin());
      r.message += "; fell back to the union of the own plans";
    } else {
      r.message += "; fell back to a searched set of " + std::to_string(chosen_count) + " positions";
    }
  }
  r.ok = bad.empty();
  if (!r.ok) r.message = "re-solved on the chosen positions, not within tolerance: " + bad;
  r.report.targets = CompareWithOwn(own, r.targets);
  r.report.lower_bound = std::min(lower_bound, chosen_count);
  r.report.proven_optimal = r.report.lower_bound >= chosen_count;
  r.report.seconds = Since(t0);
  if (Debug()) std::fprintf(stderr, "joint: %ld warm re-solves, %.2f s\n", js.checks(), r.report.seconds);
  return r;
}

const char* ToString(JointSearch s) { return s == JointSearch::kQuick ? "quick" : "thorough"; }

JointOptions JointOptions::ForSearch(JointSearch search) {
  JointOptions o;
  o.search = search;
  if (search == JointSearch::kQuick) {
    // Measured on the 1° grid (docs/estimator.md §Quick search): at tolerance
    // 0 the reweighted pools' MILPs reach 27 on the paper's and the demo's
    // bounds from any greedy start, so few restarts and no local search. At
    // tolerance > 0 the whole-grid exchange is the search (no MILP): 100
    // moves, about 5 s on the demo's grid, with the time limit as a backstop;
    // a limit in moves keeps the plan independent of the machine's load.
    o.restarts = 20;
    o.local_search_iterations = 0;
    o.exchange_time_limit_s = 60.0;
    o.exchange_max_moves = 100;
  }
  return o;
}

Status JointOptions::Validate() const {
  if (!(tolerance >= 0 && tolerance <= 10)) return InvalidArgument("plan.tolerance must be in [0, 10]");
  if (!(milp_time_limit_s >= 0)) return InvalidArgument("plan.milp_time_limit_s must be >= 0");
  if (!(exchange_time_limit_s >= 0)) return InvalidArgument("plan.exchange_time_limit_s must be >= 0");
  if (!(exchange_max_moves >= 0 && exchange_max_moves <= 10000000))
    return InvalidArgument("plan.exchange_max_moves must be in [0, 10000000]");
  if (!(pool_slack < 0 || pool_slack <= 1)) return InvalidArgument("plan.pool_slack must be <= 1");
  if (!(restarts >= 1 && restarts <= 100000)) return InvalidArgument("plan.restarts must be in [1, 100000]");
  if (!(local_search_iterations >= 0 && local_search_iterations <= 10000000))
    return InvalidArgument("plan.local_search_iterations must be in [0, 10000000]");
  return OkStatus();
}

}  // namespace standcal::estimator
