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
//    restricted to S), by the dense warm-started simplex of subset_simplex.hpp
//    (elastic columns at cost 10³·B_k keep it solvable when S does not span
//    a_k). S is within budget when v_k(S) ≤ B_k = (1 + tol)·opt_k for every k.
//  * The penalty Φ(S) = Σ_k max(0, v_k(S)/B_k − 1) is 0 exactly on
//    within-budget sets.
//  * Pricing: for a violated target, the dual y_k of its subset LP says how
//    fast a candidate j would lower v_k per unit weight, |f̄_jᵀy_k| − 1 when
//    positive (the reduced cost of the column ±f̄_j). Positions of the whole
//    grid are scored by that over the violated targets, in one pass over the
//    admissible runs in the separable form (separable_regressor.hpp: two
//    multiply-adds per candidate); the best-scored are then tried exactly.
//  * A move swaps one position of S for one probe (the best swap found,
//    tabu on the reverse move for a few iterations, so the search walks
//    across plateaus instead of cycling).
// Starting from a within-budget set of s positions, the position whose loss
// hurts least is dropped, and moves are made until Φ = 0 (then again from
// s − 1) or until too many moves pass without a new lowest Φ.
//
// Two facts keep the number of LPs down without changing any value:
//  * removing a position that target k's optimal solution on S does not use
//    leaves v_k unchanged (the solution stays feasible and optimal), so only
//    the targets using it are re-solved;
//  * adding a position only lowers v_k, so a probe is tried only on the
//    targets that are over budget without it, and its trial stops as soon as
//    its partial penalty reaches the best move's (every term is ≥ 0).
#include "joint_exchange.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <numeric>

#include "separable_regressor.hpp"
#include "subset_simplex.hpp"

namespace standcal::estimator {

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
bool Debug() {
  static const bool d = std::getenv("STANDCAL_JOINT_DEBUG") != nullptr;
  return d;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

// The columns of a set of positions, packed for SolveSubsetLp.
struct Columns {
  std::vector<double> g;  // 18 per column
  std::vector<int> ids;   // candidate indices
  int n() const { return int(ids.size()); }
  void Clear() { g.clear(), ids.clear(); }
};

// One target's optimum on a set of positions.
struct Solved {
  internal::SubsetBasis basis;
  double value = kInf;
  Vector18 lambda = Vector18::Zero();
  std::vector<int> used;  // positions (grid points) carrying weight
  bool Uses(int g) const { return std::find(used.begin(), used.end(), g) != used.end(); }
};

class Exchange {
 public:
  Exchange(const AdmissibleSet& set, const std::vector<Vector18>& targets, const std::vector<double>& budget)
      : set_(set),
        targets_(targets),
        budget_(budget),
        na_(set.grid.alpha.Count()),
        nb_(set.grid.beta.Count()),
        factored_(internal::Factor(set.Q)),
        tables_(internal::MakeTables(set.grid)),
        runs_(internal::RunsOfSet(set, factored_, tables_)) {
    const size_t points = size_t(na_) * size_t(nb_);
    start_.assign(points + 1, 0);
    for (const auto& c : set.candidates) ++start_[size_t(PointOf(c)) + 1];
    std::partial_sum(start_.begin(), start_.end(), start_.begin());
    members_.resize(set.candidates.size());
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (size_t j = 0; j < set.candidates.size(); ++j)
      members_[size_t(fill[size_t(PointOf(set.candidates[j]))]++)] = int(j);
    slot_.assign(set.candidates.size(), -1);
  }

  int points() const { return na_ * nb_; }
  bool HasCandidates(long g) const { return g >= 0 && g < points() && start_[size_t(g) + 1] > start_[size_t(g)]; }
  int K() const { return int(targets_.size()); }
  long solves() const { return solves_; }
  long failures() const { return failures_; }
  double Excess(int k, double value) const { return std::max(0.0, value / budget_[size_t(k)] - 1.0); }

  void AddColumns(int g, Columns& c) {
    for (int e = start_[size_t(g)]; e < start_[size_t(g) + 1]; ++e) {
      const int j = members_[size_t(e)];
      const Vector18& f = RegressorOf(j);
      c.g.insert(c.g.end(), f.data(), f.data() + kNumParameters);
      c.ids.push_back(j);
    }
  }
  void ColumnsOf(const std::vector<int>& positions, Columns& c) {
    c.Clear();
    for (int g : positions) AddColumns(g, c);
  }

  Solved Solve(int k, const Columns& c, const internal::SubsetBasis& warm) {
    Solved s;
    s.basis = warm;
    ++solves_;
    const auto r = internal::SolveSubsetLp(c.g.data(), c.ids.data(), c.n(), targets_[size_t(k)],
                                           1e3 * budget_[size_t(k)], s.basis);
    if (!r.ok) {
      ++failures_;
      return s;  // value +∞: the set counts as over budget for this target
    }
    s.value = r.value;
    s.lambda = r.lambda;
    const double scale = std::max(1e-300, r.weight.cwiseAbs().maxCoeff());
    for (int q = 0; q < kNumParameters; ++q) {
      const int id = s.basis.id[size_t(q)];
      if (id < 0 || std::abs(r.weight(q)) <= 1e-12 * scale) continue;
      const int g = PointOf(set_.candidates[size_t(id)]);
      if (!s.Uses(g)) s.used.push_back(g);
    }
    return s;
  }

  // Adds to score[g], for every grid point g, the rate at which weight
  // there would lower the penalty of the violated targets `violated` (with
  // their duals y): Σ over them and the point's candidates of
  // (|f̄ᵀy_k| − 1)/B_k when positive.
  void Score(const std::vector<int>& violated, const std::vector<const Vector18*>& y_of, double* score) {
    const int V = int(violated.size());
    // Per violated target, group and sign of M_p: C with f̄ᵀy/B_k = A(α)ᵀ C B(β).
    coef_.resize(size_t(V) * 6);
    thr_.resize(size_t(V));
    for (int v = 0; v < V; ++v) {
      const int k = violated[size_t(v)];
      const double inv = 1.0 / budget_[size_t(k)];
      thr_[size_t(v)] = inv;
      const Vector18 y = *y_of[size_t(v)] * inv;
      for (int p = 0; p < 3; ++p)
        for (int m = 0; m < 2; ++m)
          coef_[size_t(v) * 6 + size_t(p) * 2 + size_t(m)] = internal::DotCoef(factored_, y, p, m);
    }
    rows_.resize(size_t(V) * 18);
    double r[12];
    for (int i = 0; i < na_; ++i) {
      const double ca = tables_.ca[size_t(i)], sa = tables_.sa[size_t(i)];
      for (size_t c = 0; c < coef_.size(); ++c) {
        const Eigen::RowVector3d rr = internal::RowOf(coef_[c], ca, sa);
        rows_[3 * c] = rr(0), rows_[3 * c + 1] = rr(1), rows_[3 * c + 2] = rr(2);
      }
      double* row = score + size_t(i) * size_t(nb_);
      for (int64_t q = runs_.row_start[size_t(i)]; q < runs_.row_start[size_t(i) + 1]; ++q) {
        const internal::Run& run = runs_.runs[size_t(q)];
        const size_t cls = size_t(run.group) * 2 + size_t(run.minus);
        for (int v0 = 0; v0 < V; v0 += 4) {
          const int nt = std::min(4, V - v0);
          for (int t = 0; t < nt; ++t)
            for (int e = 0; e < 3; ++e) r[3 * t + e] = rows_[3 * (size_t(v0 + t) * 6 + cls) + size_t(e)];
          internal::AccumulateExcess(nt, tables_.cb.data() + run.k0, tables_.sb.data() + run.k0, run.k1 - run.k0, r,
                                     thr_.data() + v0, row + run.k0);
        }
      }
    }
  }

  int PointOf(const Candidate& c) const { return c.alpha_index * nb_ + c.beta_index; }

 private:
  const Vector18& RegressorOf(int j) {
    if (slot_[size_t(j)] < 0) {
      slot_[size_t(j)] = int(regressors_.size());
      regressors_.push_back(set_.RegressorOf(set_.candidates[size_t(j)]));
    }
    return regressors_[size_t(slot_[size_t(j)])];
  }

  const AdmissibleSet& set_;
  const std::vector<Vector18>& targets_;
  const std::vector<double>& budget_;
  const int na_, nb_;
  const internal::Factored factored_;
  const internal::Tables tables_;
  const internal::Runs runs_;
  std::vector<int> start_;    // grid point → its candidates members_[start_[g], start_[g + 1])
  std::vector<int> members_;  // candidate indices, grouped by grid point
  std::vector<int> slot_;     // candidate → regressors_ index (computed on first use)
  std::vector<Vector18, Eigen::aligned_allocator<Vector18>> regressors_;
  std::vector<internal::Coef, Eigen::aligned_allocator<internal::Coef>> coef_;  // pricing scratch
  std::vector<double> thr_, rows_;
  long solves_ = 0;
  long failures_ = 0;
};

}  // namespace

ExchangeResult WholeGridExchange(const AdmissibleSet& set, const std::vector<Vector18>& targets,
                                 const std::vector<double>& budget, const std::vector<std::vector<long>>& starts,
                                 double seconds, int max_moves) {
  return WholeGridExchange(std::vector<ExchangeBlock>{ExchangeBlock{&set, targets, budget}}, starts, seconds,
                           max_moves);
}

ExchangeResult WholeGridExchange(const std::vector<ExchangeBlock>& blocks, const std::vector<std::vector<long>>& starts,
                                 double seconds, int max_moves, bool grow) {
  const auto t0 = Clock::now();
  ExchangeResult r;
  if (!starts.empty()) r.positions = starts.front();
  for (const auto& b : blocks)
    if (long(b.set->candidates.size()) > kExchangeMaxCandidates) {
      r.status = "skipped";
      return r;
    }
  if (blocks.empty() || starts.empty() || seconds <= 0) {
    r.status = "nothing to do";
    return r;
  }
  // One Exchange per block; the search's targets are the (block, target)
  // pairs, block-major: pair i is target loc[i] of block blk[i].
  const int B = int(blocks.size());
  std::vector<std::unique_ptr<Exchange>> xs;
  std::vector<int> blk, loc;
  for (int b = 0; b < B; ++b) {
    xs.push_back(
        std::make_unique<Exchange>(*blocks[size_t(b)].set, blocks[size_t(b)].targets, blocks[size_t(b)].budget));
    for (int k = 0; k < xs.back()->K(); ++k) blk.push_back(b), loc.push_back(k);
  }
  const int K = int(blk.size());
  const int G = xs[0]->points();
  for (const auto& x : xs)
    if (x->points() != G) {
      r.status = "blocks on different grids";
      return r;
    }
  auto budget_of = [&](int i) { return blocks[size_t(blk[size_t(i)])].budget[size_t(loc[size_t(i)])]; };
  auto excess = [&](int i, double value) { return xs[size_t(blk[size_t(i)])]->Excess(loc[size_t(i)], value); };
  auto has_candidates = [&](long g) {
    for (const auto& x : xs)
      if (x->HasCandidates(g)) return true;
    return false;
  };
  using BlockColumns = std::vector<Columns>;  // per block
  BlockColumns cols(static_cast<size_t>(B)), rest_cols(static_cast<size_t>(B)), probe_cols(static_cast<size_t>(B));
  auto columns_of = [&](const std::vector<int>& positions, BlockColumns& c) {
    for (int b = 0; b < B; ++b) xs[size_t(b)]->ColumnsOf(positions, c[size_t(b)]);
  };
  auto solve = [&](int i, const BlockColumns& c, const internal::SubsetBasis& warm) {
    const size_t b = size_t(blk[size_t(i)]);
    return xs[b]->Solve(loc[size_t(i)], c[b], warm);
  };
  // probe_cols: `base` and the position q, for the blocks of the pairs `violated` (the only ones solved on it).
  auto probe_columns = [&](const std::vector<int>& violated, const BlockColumns& base, int q) {
    std::vector<char> needs(size_t(B), 0);
    for (int k : violated) needs[size_t(blk[size_t(k)])] = 1;
    for (int b = 0; b < B; ++b)
      if (needs[size_t(b)])
        probe_cols[size_t(b)] = base[size_t(b)], xs[size_t(b)]->AddColumns(q, probe_cols[size_t(b)]);
  };
  std::vector<double> score(size_t(G), 0.0);
  std::vector<std::pair<double, int>> scored;
  // The grid points outside the set and not just removed (`excluded`) that
  // the violated pairs' duals price best (Exchange::Score, summed over the
  // blocks). At most `count`, best first (ties: lower index first).
  auto price = [&](const std::vector<int>& violated, const std::vector<Solved>& s, int count, auto excluded) {
    std::fill(score.begin(), score.end(), 0.0);
    std::vector<int> local;
    std::vector<const Vector18*> y;
    for (int b = 0; b < B; ++b) {
      local.clear(), y.clear();
      for (int i : violated)
        if (blk[size_t(i)] == b) local.push_back(loc[size_t(i)]), y.push_back(&s[size_t(i)].lambda);
      if (!local.empty()) xs[size_t(b)]->Score(local, y, score.data());
    }
    scored.clear();
    for (int g = 0; g < G; ++g)
      if (score[size_t(g)] > 0 && !excluded(g)) scored.push_back({score[size_t(g)], g});
    auto better = [](const std::pair<double, int>& p, const std::pair<double, int>& q) {
      return p.first > q.first || (p.first == q.first && p.second < q.second);
    };
    const size_t top = std::min(scored.size(), size_t(count));
    std::partial_sort(scored.begin(), scored.begin() + long(top), scored.end(), better);
    std::vector<int> out;
    for (size_t i = 0; i < top; ++i) out.push_back(scored[i].second);
    return out;
  };

  constexpr int kProbes = 32;       // whole-grid positions tried exactly per move
  constexpr int kTabu = 6;          // moves during which a swapped pair may not swap back
  constexpr int kStall = 40;        // moves without a new lowest penalty before giving up
  constexpr int kDropAttempts = 3;  // walks from one within-budget set, each from another drop
  constexpr int kGrowStalls = 6;    // positions added in a row without lowering Φ while growing a start
  constexpr double kWithin = 1e-9;  // penalty counted as 0 (Clp, which certifies the result, works to 1e-7)

  std::vector<int> cur;
  std::vector<int> added_at(size_t(G), -1000), removed_at(size_t(G), -1000);
  std::vector<char> in(size_t(G), 0);  // cur's members (the set before the move under evaluation)

  std::vector<Solved> st(static_cast<size_t>(K)), st_rest(static_cast<size_t>(K));
  // Every target on `cur`, warm-started from its last basis.
  auto solve_all = [&]() {
    columns_of(cur, cols);
    for (int k = 0; k < K; ++k) st[size_t(k)] = solve(k, cols, st[size_t(k)].basis);
  };
  auto penalty = [&](const std::vector<Solved>& s) {
    double phi = 0;
    for (int k = 0; k < K; ++k) phi += excess(k, s[size_t(k)].value);
    return phi;
  };
  // The targets on cur without its member `out` (only those using it re-solved).
  auto solve_rest = [&](int out) {
    std::vector<int> rest = cur;
    rest.erase(rest.begin() + out);
    columns_of(rest, rest_cols);
    for (int k = 0; k < K; ++k)
      st_rest[size_t(k)] =
          st[size_t(k)].Uses(cur[size_t(out)]) ? solve(k, rest_cols, st[size_t(k)].basis) : st[size_t(k)];
  };
  // The members of cur (solved in st) ranked by what their loss costs: Φ
  // first, then the total load Σ_k v_k/B_k, so that among the drops that keep
  // every target within budget the one that leaves the most room goes (with
  // Φ alone most drops tie at 0 and the order of the set decides).
  struct Drop {
    double phi, load;
    int u;
  };
  auto rank_drops = [&]() {
    std::vector<Drop> drops;
    for (int u = 0; u < int(cur.size()); ++u) {
      solve_rest(u);
      double load = 0;
      for (int k = 0; k < K; ++k) load += st_rest[size_t(k)].value / budget_of(k);
      drops.push_back({penalty(st_rest), load, u});
    }
    std::stable_sort(drops.begin(), drops.end(),
                     [](const Drop& a, const Drop& b) { return a.phi < b.phi || (a.phi == b.phi && a.load < b.load); });
    return drops;
  };

  // Descent from each start: drop the best-ranked member while that keeps Φ
  // at 0. The smallest result (the first among equals) is where the walks start.
  std::vector<int> feasible;
  for (const auto& start : starts) {
    cur.clear();
    for (long g : start)
      if (has_candidates(g)) cur.push_back(int(g));
    std::sort(cur.begin(), cur.end());
    cur.erase(std::unique(cur.begin(), cur.end()), cur.end());
    if (cur.empty()) continue;
    solve_all();
    if (grow && !(penalty(st) <= kWithin)) {
      // Grow the start: add the whole-grid position that lowers Φ most (the
      // best-priced kProbes tried exactly) until every target is within budget.
      const size_t limit = cur.size() + 4 * kNumParameters;
      double phi = penalty(st);
      int stalls = 0;
      while (phi > kWithin && cur.size() < limit) {
        std::vector<int> violated;
        for (int k = 0; k < K; ++k)
          if (excess(k, st[size_t(k)].value) > 0) violated.push_back(k);
        const std::vector<int> probes =
            price(violated, st, kProbes, [&](int g) { return std::binary_search(cur.begin(), cur.end(), g); });
        int add = -1;
        double add_phi = phi;
        for (int q : probes) {
          probe_columns(violated, cols, q);
          double p = 0;
          for (int k : violated) {
            p += excess(k, solve(k, probe_cols, st[size_t(k)].basis).value);
            if (p >= add_phi - 1e-12) break;
          }
          if (p < add_phi - 1e-12) add_phi = p, add = q;
        }
        // No single probe lowers Φ (a degenerate vertex: the dual prices
        // columns that enter at step 0): add the best-priced one anyway, a
        // few times in a row, since adding never raises Φ and the descent
        // drops what is not needed.
        if (add < 0 && !probes.empty() && ++stalls <= kGrowStalls) add = probes.front();
        if (add < 0) break;
        if (add_phi < phi - 1e-12) stalls = 0;
        cur.insert(std::lower_bound(cur.begin(), cur.end(), add), add);
        solve_all();
        phi = penalty(st);
      }
      if (Debug())
        std::fprintf(stderr, "joint exchange: a start grown to %zu positions, penalty %.4g\n", cur.size(), phi);
    }
    if (!(penalty(st) <= kWithin)) {
      if (Debug()) std::fprintf(stderr, "joint exchange: a start of %zu positions is not within budget\n", cur.size());
      continue;
    }
    const size_t from = cur.size();
    while (cur.size() > 1) {
      const std::vector<Drop> drops = rank_drops();
      if (!(drops.front().phi <= kWithin)) break;
      cur.erase(cur.begin() + drops.front().u);
      solve_all();
    }
    ++r.starts;
    if (Debug())
      std::fprintf(stderr, "joint exchange: descent from %zu positions to %zu, %.2f s\n", from, cur.size(), Since(t0));
    if (feasible.empty() || cur.size() < feasible.size()) feasible = cur;
  }
  if (feasible.empty()) {
    r.status = "no start within budget";
    r.seconds = Since(t0);
    return r;
  }
  r.positions.assign(feasible.begin(), feasible.end());

  int iteration = 0;
  bool timed_out = false, out_of_moves = false;
  // Walks from the last within-budget set; a failed walk is retried with the
  // next-best drop (a different start of the walk), up to kDropAttempts.
  int attempt = 0;
  while (!timed_out && !out_of_moves && feasible.size() > 1 &&
         attempt < std::min(kDropAttempts, int(feasible.size()))) {
    cur = feasible;
    std::fill(in.begin(), in.end(), 0);
    for (int g : cur) in[size_t(g)] = 1;
    solve_all();
    const std::vector<Drop> drops = rank_drops();
    const double drop_penalty = drops[size_t(attempt)].phi;
    const int drop = drops[size_t(attempt)].u;
    if (!(drop_penalty < kInf)) break;  // the subset LPs failed (numerical trouble): keep the last set
    in[size_t(cur[size_t(drop)])] = 0;
    removed_at[size_t(cur[size_t(drop)])] = iteration;
    cur.erase(cur.begin() + drop);
    solve_all();
    double best_phi = drop_penalty;
    int since_best = 0;
    if (Debug())
      std::fprintf(stderr, "joint exchange: %zu positions, after the drop penalty %.4g\n", cur.size(), best_phi);
    while (best_phi > kWithin && since_best < kStall) {
      if (Since(t0) > seconds) {
        timed_out = true;
        break;
      }
      if (max_moves > 0 && iteration >= max_moves) {
        out_of_moves = true;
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
        solve_rest(out);
        std::vector<int> violated;
        for (int k = 0; k < K; ++k)
          if (excess(k, st_rest[size_t(k)].value) > 0) violated.push_back(k);
        if (violated.empty()) continue;  // cannot happen: cur itself is over budget
        const std::vector<int> probes = price(violated, st_rest, kProbes, [&](int g) {
          return in[size_t(g)] || iteration - removed_at[size_t(g)] < kTabu;
        });
        // Adding a probe only lowers v_k: the targets within budget stay within.
        for (int q : probes) {
          probe_columns(violated, rest_cols, q);
          double phi = 0;
          for (int k : violated) {
            phi += excess(k, solve(k, probe_cols, st_rest[size_t(k)].basis).value);
            if (phi >= move_phi - 1e-12) break;  // cannot beat the best move
          }
          if (phi < move_phi - 1e-12) {
            move_phi = phi;
            p_in = q;
            move_out = out;
          }
        }
      }
      if (p_in < 0) break;
      const int p_out = cur[size_t(move_out)];
      in[size_t(p_out)] = 0;
      in[size_t(p_in)] = 1;
      removed_at[size_t(p_out)] = added_at[size_t(p_in)] = iteration;
      cur[size_t(move_out)] = p_in;
      solve_all();
      ++iteration;
      if (move_phi < best_phi - 1e-12) {
        best_phi = move_phi;
        since_best = 0;
      } else {
        ++since_best;
      }
      if (Debug() && iteration % 10 == 0)
        std::fprintf(stderr, "joint exchange: move %d, %zu positions, penalty %.4g (lowest %.4g), %.2f s\n", iteration,
                     cur.size(), move_phi, best_phi, Since(t0));
    }
    if (best_phi > kWithin) {
      ++attempt;
      continue;
    }
    // Φ = 0 was reached by the last move (or the drop): cur is within budget.
    feasible = cur;
    attempt = 0;
    r.positions.assign(cur.begin(), cur.end());
    if (Debug())
      std::fprintf(stderr, "joint exchange: within budget on %zu positions, %.2f s\n", cur.size(), Since(t0));
  }
  std::sort(r.positions.begin(), r.positions.end());
  r.iterations = iteration;
  for (const auto& x : xs) r.lp_solves += x->solves(), r.lp_failures += x->failures();
  r.seconds = Since(t0);
  r.status = timed_out ? "time limit" : out_of_moves ? "move limit" : "stalled";
  return r;
}

}  // namespace standcal::estimator
