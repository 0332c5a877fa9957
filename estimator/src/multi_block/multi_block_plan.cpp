// Several blocks in one run: see multi_block_plan.hpp for the model and method.
#include "standcal/estimator/multi_block_plan.hpp"

#include <ClpSimplex.hpp>
#include <CoinPackedMatrix.hpp>

#include <fmt/format.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <unordered_map>
#include <unordered_set>

#include "joint_exchange.hpp"
#include "position_lp.hpp"
#include "standcal/estimator/joint_plan.hpp"

namespace standcal::estimator {

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// As the single-block search (joint_plan.cpp): exactly tight is 1 − |f̄ᵀλ̂| ≤
// 1e-7, the budget keeps a relative 1e-6 for the LP's tolerances, and at
// tolerance > 0 columns up to twice the tolerance in dual slack qualify.
constexpr double kTightSlack = 1e-7;
constexpr double kExactSlack = 1e-6;
// Pool: positions by popularity ((block, target) pairs tight there) up to
// about this many, besides the single plans and the own supports.
constexpr long kPoolPositions = 3000;
constexpr int kRestarts = 24;
// At tolerance > 0, a pair counts towards a position's popularity when its
// dual slack there is at most this many tolerances (the LPs' columns: 2).
constexpr double kPopularSlack = 1.0;
// The whole-grid exchange's budgets: (1 + tolerance)·opt, or opt for the
// targets kept at their optimum, times this much for the subset simplex's
// rounding (the certified re-solve allows kExactSlack).
constexpr double kExchangeSlack = 1e-8;

bool SameGrid(const Grid& a, const Grid& b) {
  auto same = [](const GridAxis& x, const GridAxis& y) {
    return x.start_deg == y.start_deg && x.stop_deg == y.stop_deg && x.step_deg == y.step_deg;
  };
  return same(a.alpha, b.alpha) && same(a.beta, b.beta);
}
bool SameSolver(const SolverOptions& a, const SolverOptions& b) {
  return a.kind == b.kind && a.support_threshold == b.support_threshold && a.polish == b.polish &&
         a.clp_warm_start == b.clp_warm_start && a.ipopt_tolerance == b.ipopt_tolerance &&
         a.ipopt_max_iterations == b.ipopt_max_iterations && a.optimality_tolerance == b.optimality_tolerance &&
         a.fast_pricing_tolerance == b.fast_pricing_tolerance;
}
bool SameJoint(const JointOptions& a, const JointOptions& b) {
  return a.joint == b.joint && a.search == b.search && a.tolerance == b.tolerance &&
         a.milp_time_limit_s == b.milp_time_limit_s && a.pool_slack == b.pool_slack && a.restarts == b.restarts &&
         a.local_search_iterations == b.local_search_iterations && a.exchange_time_limit_s == b.exchange_time_limit_s &&
         a.exchange_max_moves == b.exchange_max_moves;
}
bool SameMotion(const MotionOptions& a, const MotionOptions& b) {
  return a.speed_deg_s == b.speed_deg_s && a.accel_deg_s2 == b.accel_deg_s2 && a.settle_s == b.settle_s &&
         a.dwell_s == b.dwell_s && a.block_settle_s == b.block_settle_s;
}

using Point = std::pair<int, int>;  // (alpha index, beta index)
Point PointOf(const Grid& g, double alpha_deg, double beta_deg) {
  return {int(std::llround((alpha_deg - g.alpha.start_deg) / g.alpha.step_deg)),
          int(std::llround((beta_deg - g.beta.start_deg) / g.beta.step_deg))};
}
std::vector<Point> PointsOf(const Grid& g, const std::vector<PlanPosition>& ps) {
  std::vector<Point> out;
  for (const auto& p : ps) out.push_back(PointOf(g, p.alpha_deg, p.beta_deg));
  return out;
}

// One (block, target)'s feasibility LP over its pool columns (position_lp.hpp).
using Model = internal::PositionLp;

class MultiSearch {
 public:
  // exact_stand: block 1's stand targets at tolerance 0 (MultiBlockOptions).
  MultiSearch(const std::vector<AdmissibleSet>& sets, const std::vector<const Plan*>& own,
              const std::vector<Point>& must, double tolerance, bool exact_stand)
      : tol_(std::max(tolerance, 0.0)) {
    const Grid& g = sets[0].grid;
    nb_ = g.beta.Count();
    const double slack = tol_ <= 0 ? kTightSlack : std::max(2 * tol_, kTightSlack);
    // At tolerance > 0 a position is popular for the (block, target) pairs
    // whose columns there the LPs may use (within `slack`), not only the
    // exactly tight ones: a position nearly tight for several blocks at once
    // is what a shared plan of mountings with few common tight positions needs.
    const double popular_slack = tol_ <= 0 ? kTightSlack : tol_ * kPopularSlack;
    // Duals normalised to feasibility on each block's grid, popularity of each position.
    lambda_.resize(sets.size());
    std::unordered_map<long, int> popularity;
    for (size_t b = 0; b < sets.size(); ++b) {
      const auto& targets = own[b]->targets;
      std::vector<double> maxabs(targets.size(), 0.0);
      for (const auto& c : sets[b].candidates) {
        const Vector18 f = sets[b].RegressorOf(c);
        for (size_t k = 0; k < targets.size(); ++k) maxabs[k] = std::max(maxabs[k], std::abs(f.dot(targets[k].dual)));
      }
      for (size_t k = 0; k < targets.size(); ++k) lambda_[b].push_back(targets[k].dual / std::max(maxabs[k], 1e-300));
      std::unordered_map<long, uint32_t> mask;
      for (const auto& c : sets[b].candidates) {
        const Vector18 f = sets[b].RegressorOf(c);
        for (size_t k = 0; k < targets.size(); ++k)
          if (1.0 - std::abs(f.dot(lambda_[b][k])) <= popular_slack) mask[Key(c)] |= 1u << k;
      }
      for (const auto& [key, m] : mask) popularity[key] += __builtin_popcount(m);
    }
    // Pool: the positions every plan may need (the single plans, the own
    // supports: with all their columns, so the pool is feasible at any
    // tolerance), then the most popular positions.
    std::map<long, int> pool;
    std::unordered_set<long> full;
    for (const auto& p : must) full.insert(Key(p));
    for (size_t b = 0; b < sets.size(); ++b)
      for (const auto& t : own[b]->targets)
        for (const auto& w : t.weights) full.insert(Key(PointOf(g, w.alpha_deg, w.beta_deg)));
    for (long key : full) pool.emplace(key, 0);
    std::vector<long> by_popularity;
    for (const auto& [key, n] : popularity) by_popularity.push_back(key);
    std::sort(by_popularity.begin(), by_popularity.end(),
              [&](long a, long b) { return popularity[a] != popularity[b] ? popularity[a] > popularity[b] : a < b; });
    for (long key : by_popularity) {
      if (long(pool.size()) >= kPoolPositions) break;
      pool.emplace(key, 0);
    }
    for (auto& [key, id] : pool) {
      id = int(keys_.size());
      id_.emplace(key, id);
      keys_.push_back(key);
      popularity_.push_back(popularity.count(key) ? popularity[key] : 0);
    }
    const int P = int(keys_.size());
    for (size_t b = 0; b < sets.size(); ++b)
      for (size_t k = 0; k < own[b]->targets.size(); ++k) {
        const TargetSolution& s = own[b]->targets[k];
        Model& m = models_.emplace_back();
        m.columns_at.assign(P, {});
        std::vector<int> rows, cols;
        std::vector<double> vals;
        for (const auto& c : sets[b].candidates) {
          const auto it = pool.find(Key(c));
          if (it == pool.end()) continue;
          const Vector18 f = sets[b].RegressorOf(c);
          const double d = f.dot(lambda_[b][k]);
          const bool all = full.count(it->first) > 0;
          for (const double sign : {1.0, -1.0}) {
            if (!all && 1.0 - sign * d > slack) continue;
            const int col = int(m.position.size());
            m.position.push_back(it->second);
            m.columns_at[it->second].push_back(col);
            for (int i = 0; i < kNumParameters; ++i)
              if (f(i) != 0.0) {
                rows.push_back(i);
                cols.push_back(col);
                vals.push_back(sign * f(i));
              }
            rows.push_back(kNumParameters);
            cols.push_back(col);
            vals.push_back(1.0);
          }
        }
        const int n = int(m.position.size());
        CoinPackedMatrix matrix(true, rows.data(), cols.data(), vals.data(), CoinBigIndex(vals.size()));
        matrix.setDimensions(kNumParameters + 1, n);
        std::vector<double> lo(n, 0.0), up(n, COIN_DBL_MAX), cost(n, 1.0);
        std::vector<double> rlo(s.target.a.data(), s.target.a.data() + kNumParameters), rup = rlo;
        rlo.push_back(-COIN_DBL_MAX);
        const bool exact = exact_stand && b == 0 && IsStandTarget(s.target.a);
        rup.push_back(s.guaranteed_error * (1 + (exact ? 0.0 : tol_)) * (1 + kExactSlack));
        m.lp.setLogLevel(0);
        m.lp.loadProblem(matrix, lo.data(), up.data(), cost.data(), rlo.data(), rup.data());
        m.lp.scaling(0);  // as joint_plan.cpp: scaled Clp misreported optimality on these models
      }
  }

  int pool_positions() const { return int(keys_.size()); }

  // Randomised greedy removal (as JointSolver::Search): even restarts drop
  // the least popular positions first, odd ones in a random order; costs
  // steer every LP's vertex towards popular positions. The smallest set.
  std::vector<Point> Search(int restarts, int swap_moves, const std::vector<std::vector<Point>>& prefer,
                            std::mt19937& rng) {
    const int P = int(keys_.size());
    std::vector<int> best;
    for (int r = 0; r < restarts; ++r) {
      std::vector<int> order(P);
      std::iota(order.begin(), order.end(), 0);
      std::shuffle(order.begin(), order.end(), rng);
      // The first restarts keep one block's single plan to the end (when it
      // serves every block, as for mountings that permute the axes, the
      // greedy finds it); then even restarts drop the least popular first.
      std::vector<char> keep(P, 0);
      if (r < int(prefer.size()))
        for (const Point& q : prefer[size_t(r)])
          if (auto it = id_.find(Key(q)); it != id_.end()) keep[size_t(it->second)] = 1;
      if (r < int(prefer.size()) || r % 2 == 0)
        std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
          return keep[a] != keep[b] ? keep[a] < keep[b] : popularity_[a] < popularity_[b];
        });
      std::uniform_real_distribution<double> noise(0.5, 1.5);
      std::vector<double> cost(P);
      for (int p = 0; p < P; ++p) cost[p] = noise(rng) / (1.0 + popularity_[p] + (keep[p] ? 18.0 : 0.0));
      bool feasible = true;
      for (auto& m : models_) {
        for (size_t c = 0; c < m.position.size(); ++c) m.lp.setObjectiveCoefficient(int(c), cost[m.position[c]]);
        for (int p = 0; p < P; ++p) m.SetPosition(p, true);
        m.lp.dual();
        feasible = feasible && m.Ok();
      }
      if (!feasible) return {};
      std::vector<char> in(P, 1);
      for (int p : order)
        if (TryRemove(p)) in[p] = 0;
      std::vector<int> found;
      for (int p = 0; p < P; ++p)
        if (in[p]) found.push_back(p);
      if (best.empty() || found.size() < best.size()) best = std::move(found);
    }
    if (!best.empty() && swap_moves > 0) best = LocalSearch(best, swap_moves, rng);
    std::vector<Point> out;
    for (int p : best) out.push_back({int(keys_[p] / nb_), int(keys_[p] % nb_)});
    return out;
  }

  // Plateau local search (as JointSolver::LocalSearch): swap a chosen
  // position for an unchosen one when every target stays within budget, then
  // try to drop each chosen one; the smallest set seen.
  std::vector<int> LocalSearch(std::vector<int> best, int moves, std::mt19937& rng) {
    const int P = int(keys_.size());
    std::vector<char> in(P, 0);
    for (int p : best) in[size_t(p)] = 1;
    for (auto& m : models_) {
      for (int p = 0; p < P; ++p) m.SetPosition(p, in[size_t(p)] != 0);
      m.lp.dual();
    }
    std::vector<int> cur = best;
    for (int it = 0; it < moves && cur.size() > 1 && int(cur.size()) < P; ++it) {
      const int p = cur[std::uniform_int_distribution<size_t>(0, cur.size() - 1)(rng)];
      int q = 0;
      do q = std::uniform_int_distribution<int>(0, P - 1)(rng);
      while (in[size_t(q)]);
      for (auto& m : models_) m.SetPosition(q, true);  // adding a position never hurts
      in[size_t(q)] = 1;
      if (!TryRemove(p)) {
        if (TryRemove(q)) in[size_t(q)] = 0;  // back to the set before the move
        cur.clear();
        for (int r = 0; r < P; ++r)
          if (in[size_t(r)]) cur.push_back(r);
        continue;
      }
      in[size_t(p)] = 0;
      cur.clear();
      for (int r = 0; r < P; ++r)
        if (in[size_t(r)]) cur.push_back(r);
      std::shuffle(cur.begin(), cur.end(), rng);
      for (int r : cur)
        if (TryRemove(r)) in[size_t(r)] = 0;
      cur.clear();
      for (int r = 0; r < P; ++r)
        if (in[size_t(r)]) cur.push_back(r);
      if (cur.size() < best.size()) best = cur;
    }
    return best;
  }

 private:
  long Key(const Candidate& c) const { return long(c.alpha_index) * nb_ + c.beta_index; }
  long Key(const Point& p) const { return long(p.first) * nb_ + p.second; }

  // Drops p when every model whose solution uses it stays feasible without it.
  bool TryRemove(int p) {
    std::vector<Model*> affected;
    for (auto& m : models_)
      if (m.Uses(p)) affected.push_back(&m);
    size_t done = 0;
    bool ok = true;
    for (Model* m : affected) {
      m->SetPosition(p, false);
      m->lp.dual();
      ++done;
      if (!m->Ok()) {
        ok = false;
        break;
      }
    }
    if (ok) {
      for (auto& m : models_) m.SetPosition(p, false);
      return true;
    }
    for (size_t i = 0; i < done; ++i) {
      affected[i]->SetPosition(p, true);
      affected[i]->lp.dual();
    }
    return false;
  }

  double tol_ = 0;
  int nb_ = 0;
  std::vector<std::vector<Vector18>> lambda_;
  std::vector<long> keys_;
  std::unordered_map<long, int> id_;  // key → pool position
  std::vector<int> popularity_;
  std::vector<Model> models_;  // block-major, targets in order
};

RunTime RunTimeOf(const Plan& p) {
  return p.run_time ? *p.run_time : ExpectedRunTime(OrderForMoveTime(p.positions, p.options.motion), p.options.motion);
}

// Every block re-solved on `points`; the shared positions (union of the
// blocks' supports, visiting order) and each block's plan on them.
std::string Finish(const std::vector<PlanOptions>& blocks, const std::vector<AdmissibleSet>& sets,
                   const std::vector<const Plan*>& own, const std::vector<Point>& points, bool exact_stand,
                   MultiBlockPlan& out) {
  const PlanOptions& o = blocks[0];
  std::string bad;
  out.blocks.assign(blocks.size(), Plan{});
  std::vector<TargetSolution> all;
  for (size_t b = 0; b < blocks.size(); ++b) {
    Plan& plan = out.blocks[b];
    plan.options = blocks[b];
    plan.summary = own[b]->summary;
    // Without plan.joint each block keeps its per-target plans (their supports make up `points`).
    plan.targets = own[b]->targets;
    const std::string why =
        o.joint.joint ? ResolveOnPoints(sets[b], own[b]->targets, points, o.joint.tolerance, o.solver, plan.targets)
                      : std::string();
    if (!why.empty()) bad += fmt::format("{}block {}: {}", bad.empty() ? "" : "; ", b + 1, why);
    for (size_t k = 0; exact_stand && b == 0 && k < plan.targets.size(); ++k)
      if (IsStandTarget(plan.targets[k].target.a) &&
          plan.targets[k].guaranteed_error > own[b]->targets[k].guaranteed_error * (1 + kExactSlack) + 1e-9)
        bad +=
            fmt::format("{}block 1: {} not at its own optimum", bad.empty() ? "" : "; ", plan.targets[k].target.name);
    for (TargetSolution t : plan.targets) {
      t.target.name = fmt::format("block{}.{}", b + 1, t.target.name);
      all.push_back(std::move(t));
    }
  }
  out.positions = OrderForMoveTime(UnionOfPositions(all), o.motion);
  out.run_time = ExpectedRunTime(out.positions, o.motion);
  for (size_t b = 0; b < blocks.size(); ++b) {
    Plan& plan = out.blocks[b];
    // The block's positions are the shared ones (it is read at each), with its own targets and groups.
    std::map<Point, PlanPosition> used;
    for (const auto& p : UnionOfPositions(plan.targets)) used[PointOf(o.grid, p.alpha_deg, p.beta_deg)] = p;
    for (const auto& p : out.positions) {
      auto it = used.find(PointOf(o.grid, p.alpha_deg, p.beta_deg));
      plan.positions.push_back(it != used.end() ? it->second : PlanPosition{p.alpha_deg, p.beta_deg, {}, {}});
    }
    plan.run_time = out.run_time;
    JointReport report;
    report.tolerance = o.joint.tolerance;
    report.source = fmt::format("multi-block plan, block {} of {}", b + 1, blocks.size());
    report.targets = CompareWithOwn(own[b]->targets, plan.targets);
    report.union_positions = int(own[b]->positions.size());
    plan.joint = std::move(report);
    PlanSummary& s = plan.summary;
    s.targets_solved = 0;
    for (const auto& t : plan.targets) s.targets_solved += t.status == SolveStatus::kOptimal;
    s.positions = int(plan.positions.size());
    s.ok = bad.empty() && s.targets_solved == int(plan.targets.size());
    s.message = fmt::format("multi-block plan, block {} of {}: {} shared positions", b + 1, blocks.size(), s.positions);
  }
  return bad;
}

}  // namespace

Status ValidateMultiBlock(const std::vector<PlanOptions>& blocks) {
  if (blocks.empty() || blocks.size() > size_t(kMaxBlocks))
    return InvalidArgument(fmt::format("a multi-block plan takes 1 to {} blocks, not {}", kMaxBlocks, blocks.size()));
  for (size_t b = 0; b < blocks.size(); ++b) {
    if (Status s = blocks[b].Validate(); !s)
      return InvalidArgument(fmt::format("block {}: {}", b + 1, s.error().message));
    const PlanOptions& x = blocks[0];
    const PlanOptions& y = blocks[b];
    const char* differs = !SameGrid(x.grid, y.grid)          ? "grid"
                          : x.convention != y.convention     ? "convention"
                          : x.sigma != y.sigma               ? "sigma"
                          : !SameSolver(x.solver, y.solver)  ? "solver"
                          : !SameJoint(x.joint, y.joint)     ? "plan (joint search options)"
                          : !SameMotion(x.motion, y.motion)  ? "plan (motion options)"
                          : x.bounds.v_max != y.bounds.v_max ? "bounds.v_max (the stand is shared)"
                                                             : nullptr;
    if (differs)
      return InvalidArgument(
          fmt::format("block {}: {} differs from block 1's; the blocks share the stand, so only "
                      "mounting.Q, bounds.u_max and the envelope may differ",
                      b + 1, differs));
  }
  return OkStatus();
}

MultiBlockPlan ComputeMultiBlockPlan(const std::vector<PlanOptions>& blocks, const MultiBlockOptions& search) {
  const auto t0 = Clock::now();
  MultiBlockPlan out;
  if (Status s = ValidateMultiBlock(blocks); !s) {
    out.message = s.error().message;
    return out;
  }
  const PlanOptions& o = blocks[0];
  // Each block's own optima (the certificates) and single-block plan (the baseline).
  std::vector<Plan> own(blocks.size());
  for (size_t b = 0; b < blocks.size(); ++b) {
    own[b] = o.joint.joint ? ComputeOwnOptima(blocks[b]) : ComputePlan(blocks[b]);
    out.single_plans.push_back(o.joint.joint ? ComputeJointFromOwn(blocks[b], own[b]) : own[b]);
    if (!out.single_plans[b].summary.ok) {
      out.message = fmt::format("block {}: {}", b + 1, out.single_plans[b].summary.message);
      return out;
    }
    out.single_run_times.push_back(RunTimeOf(out.single_plans[b]));
    out.single_total_s += out.single_run_times[b].total_s;
  }
  if (blocks.size() == 1) {
    // One block: exactly the single-block plan.
    out.blocks = out.single_plans;
    out.positions = o.joint.joint ? out.blocks[0].positions : OrderForMoveTime(out.blocks[0].positions, o.motion);
    out.run_time = out.single_run_times[0];
    out.ok = true;
    out.message = out.blocks[0].summary.message;
    out.seconds = Since(t0);
    return out;
  }
  std::vector<AdmissibleSet> sets;
  for (const auto& b : blocks) sets.push_back(BuildAdmissibleSet(b.grid, b.Q, b.bounds));
  std::vector<const Plan*> own_ptr;
  for (const auto& p : own) own_ptr.push_back(&p);
  // The union of the single plans: every block within tolerance (its own plan is there).
  std::vector<Point> fallback;
  for (const auto& p : out.single_plans)
    for (const Point& q : PointsOf(o.grid, p.positions)) fallback.push_back(q);
  // Block 1's stand targets at their own optimum: their own supports join the fallback.
  const bool exact_stand = search.stand_at_optimum && o.joint.joint && o.joint.tolerance > 0;
  for (const auto& t : own[0].targets)
    if (exact_stand && IsStandTarget(t.target.a))
      for (const auto& w : t.weights) fallback.push_back(PointOf(o.grid, w.alpha_deg, w.beta_deg));
  std::sort(fallback.begin(), fallback.end());
  fallback.erase(std::unique(fallback.begin(), fallback.end()), fallback.end());
  std::vector<Point> chosen = fallback;
  if (o.joint.joint) {
    MultiSearch ms(sets, own_ptr, fallback, o.joint.tolerance, exact_stand);
    out.pool_positions = ms.pool_positions();
    std::mt19937 rng(20221);  // fixed seed: the same plan every time
    std::vector<std::vector<Point>> prefer;
    for (const auto& p : out.single_plans) prefer.push_back(PointsOf(o.grid, p.positions));
    const int restarts = std::min(kRestarts, std::max(o.joint.restarts, 1)) + int(blocks.size());
    const std::vector<Point> found = ms.Search(restarts, search.swap_moves, prefer, rng);
    if (!found.empty() && found.size() < chosen.size()) chosen = found;
    out.searched_positions = int(chosen.size());
  }
  // The whole-grid exchange (joint_exchange.hpp) for every block at once,
  // from the pool search's set and from the union of the single plans: it
  // reaches positions of the whole grid that no pool holds, which a block
  // whose mounting shares few positions with the others needs.
  std::vector<Point> searched = chosen;
  // Not at tolerance 0 (as the single-block search): measured on the demo's
  // grid it found nothing smaller there and ran into its time limit.
  if (o.joint.joint && search.exchange && o.joint.tolerance > 0 && o.joint.exchange_time_limit_s > 0) {
    std::vector<ExchangeBlock> xb(blocks.size());
    for (size_t b = 0; b < blocks.size(); ++b) {
      xb[b].set = &sets[b];
      for (const auto& t : own[b].targets) {
        const bool exact = exact_stand && b == 0 && IsStandTarget(t.target.a);
        xb[b].targets.push_back(t.target.a);
        xb[b].budget.push_back(t.guaranteed_error * (1 + (exact ? 0.0 : std::max(o.joint.tolerance, 0.0))) *
                               (1 + kExchangeSlack));
      }
    }
    const long nb = o.grid.beta.Count();
    auto keys = [&](const std::vector<Point>& ps) {
      std::vector<long> k;
      for (const Point& p : ps) k.push_back(long(p.first) * nb + p.second);
      return k;
    };
    // Starts: the pool search's set, the single plans' union, and each
    // block's single plan grown until every block is within budget (the
    // largest single plan first: the hardest block's positions are the ones
    // the others can least do without).
    std::vector<std::vector<long>> starts{keys(chosen), keys(fallback)};
    std::vector<size_t> by_size(blocks.size());
    std::iota(by_size.begin(), by_size.end(), size_t(0));
    std::stable_sort(by_size.begin(), by_size.end(), [&](size_t a, size_t b) {
      return out.single_plans[a].positions.size() > out.single_plans[b].positions.size();
    });
    // With block 1's stand targets at their optimum their own supports join
    // each start (a single position seldom lowers a target held at its
    // optimum, so growing alone stalls there).
    std::vector<Point> stand_supports;
    for (const auto& t : own[0].targets)
      if (exact_stand && IsStandTarget(t.target.a))
        for (const auto& w : t.weights) stand_supports.push_back(PointOf(o.grid, w.alpha_deg, w.beta_deg));
    for (size_t b : by_size) {
      std::vector<Point> start = PointsOf(o.grid, out.single_plans[b].positions);
      start.insert(start.end(), stand_supports.begin(), stand_supports.end());
      starts.push_back(keys(start));
    }
    // More blocks, more targets over budget after each drop: moves in proportion.
    const int moves = o.joint.exchange_max_moves * int(blocks.size());
    const ExchangeResult x = WholeGridExchange(xb, starts, o.joint.exchange_time_limit_s, moves, true);
    out.exchange_status = fmt::format("{} after {} moves, {} subset LPs, {:.1f} s; {} of {} starts within budget",
                                      x.status, x.iterations, x.lp_solves, x.seconds, x.starts, starts.size());
    if (!x.positions.empty() && x.positions.size() < chosen.size()) {
      chosen.clear();
      for (long k : x.positions) chosen.push_back({int(k / nb), int(k % nb)});
    }
  }
  std::string bad = Finish(blocks, sets, own_ptr, chosen, exact_stand, out);
  if (!bad.empty() && chosen != searched) {
    out.message = "the certified re-solve refused the exchanged set (" + bad + "); fell back to the searched set";
    chosen = searched;
    bad = Finish(blocks, sets, own_ptr, chosen, exact_stand, out);
  }
  if (!bad.empty() && chosen != fallback) {
    out.message = "the certified re-solve refused the searched set (" + bad + "); fell back to the single plans' union";
    bad = Finish(blocks, sets, own_ptr, fallback, exact_stand, out);
  }
  out.ok = bad.empty();
  if (!out.ok) out.message = "re-solved on the shared positions, not within tolerance: " + bad;
  if (out.ok && out.message.empty())
    out.message =
        fmt::format("{} blocks, {} shared positions ({:.0f} s) against {} single runs ({:.0f} s together)",
                    blocks.size(), out.positions.size(), out.run_time.total_s, blocks.size(), out.single_total_s);
  out.seconds = Since(t0);
  return out;
}

bool IsStandTarget(const Vector18& a) { return a.tail(kNumParameters - 3).isZero() && !a.head(3).isZero(); }

double BlockError(const MultiBlockPlan& plan, int b, const std::string& name) {
  if (b < 0 || b >= int(plan.blocks.size())) return -1;
  for (const auto& t : plan.blocks[size_t(b)].targets)
    if (t.target.name == name) return t.guaranteed_error;
  return -1;
}

}  // namespace standcal::estimator
