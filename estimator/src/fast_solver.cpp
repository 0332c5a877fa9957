// The fast plan solver: column generation on the primal LP of MODEL.md §5
// (equivalently constraint generation on its 18-variable dual).
//
//   primal  min Σ|w_j|  s.t.  Σ w_j f̄_j = a          (j over admissible candidates)
//   dual    max aᵀλ     s.t.  |f̄_jᵀλ| ≤ 1  for all j
//
// * A small dense primal simplex (18×18 basis, free weights with |w| costs,
//   long-step ratio test that lets basic weights change sign) solves the LP
//   restricted to a candidate *pool* shared by all targets.
// * Pricing: the candidates are never stored. Every regressor entry is a
//   product of one of (1, cos α, sin α) and one of (1, cos β, sin β)
//   (MODEL.md §2–3), so f̄_p(α, β)ᵀλ = A(α)ᵀ C B(β) with a 3×3 matrix C per
//   (target, group, sign of M_p). For one α row that is r0 + r1 cos β + r2 sin β:
//   two fused multiply-adds per candidate in a vectorised pass over per-β tables.
// * Admissibility is computed once per solve in the same factored form and
//   stored as runs of β indices per (α row, group) with a constant sign of M_p
//   (memory O(rows), not O(grid)). Where the factored margin is within 1e-10 of
//   the threshold the exact SignMargin decides, so the candidate set is
//   identical to BuildAdmissibleSet's.
// * Levels: the pool starts as a coarse sub-grid; each level (stride 4× finer)
//   is priced until no candidate of it violates the dual; the last level is the
//   full grid, whose final pass is the optimality certificate:
//   aᵀλ / max_j |f̄_jᵀλ| is a lower bound on every unbiased estimator's Σ|w|.
// * The final weights are polished by internal::FinishSolution on the basis.
// Any failure (rank-deficient pool, iteration limits, a certificate that does
// not close) falls back to the Clp reference path for that target.
#include <immintrin.h>

#include <fmt/format.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numeric>
#include <tuple>
#include <unordered_map>

#include "separable_regressor.hpp"
#include "solvers.hpp"

namespace standcal::estimator {
namespace {

using internal::Coef;
using internal::DotCoef;
using internal::Factored;
using internal::RowOf;
using internal::Run;
using internal::Runs;
using internal::Tables;

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// ---------------------------------------------------------------------------
// Pricing kernels: max_k |r0 + r1 cb[k] + r2 sb[k]| for up to 4 targets at once.
template <int NT>
__attribute__((target("avx2,fma"))) void MaxAbsAvx2(const double* cb, const double* sb, int n, const double* r,
                                                    double* out) {
  const __m256d sign = _mm256_set1_pd(-0.0);
  __m256d r0[NT], r1[NT], r2[NT], mx[NT];
  for (int t = 0; t < NT; ++t) {
    r0[t] = _mm256_set1_pd(r[3 * t]);
    r1[t] = _mm256_set1_pd(r[3 * t + 1]);
    r2[t] = _mm256_set1_pd(r[3 * t + 2]);
    mx[t] = _mm256_setzero_pd();
  }
  int k = 0;
  for (; k + 4 <= n; k += 4) {
    const __m256d c = _mm256_loadu_pd(cb + k), s = _mm256_loadu_pd(sb + k);
    for (int t = 0; t < NT; ++t) {
      const __m256d v = _mm256_fmadd_pd(r2[t], s, _mm256_fmadd_pd(r1[t], c, r0[t]));
      mx[t] = _mm256_max_pd(mx[t], _mm256_andnot_pd(sign, v));
    }
  }
  for (int t = 0; t < NT; ++t) {
    alignas(32) double lanes[4];
    _mm256_store_pd(lanes, mx[t]);
    double m = std::max(std::max(lanes[0], lanes[1]), std::max(lanes[2], lanes[3]));
    for (int kk = k; kk < n; ++kk) m = std::max(m, std::abs(r[3 * t] + r[3 * t + 1] * cb[kk] + r[3 * t + 2] * sb[kk]));
    out[t] = m;
  }
}

template <int NT>
void MaxAbsScalar(const double* cb, const double* sb, int n, const double* r, double* out) {
  for (int t = 0; t < NT; ++t) {
    double m = 0;
    for (int k = 0; k < n; ++k) m = std::max(m, std::abs(r[3 * t] + r[3 * t + 1] * cb[k] + r[3 * t + 2] * sb[k]));
    out[t] = m;
  }
}

void MaxAbs(int nt, const double* cb, const double* sb, int n, const double* r, double* out) {
  if (internal::HaveAvx2()) {
    switch (nt) {
      case 4:
        return MaxAbsAvx2<4>(cb, sb, n, r, out);
      case 3:
        return MaxAbsAvx2<3>(cb, sb, n, r, out);
      case 2:
        return MaxAbsAvx2<2>(cb, sb, n, r, out);
      default:
        return MaxAbsAvx2<1>(cb, sb, n, r, out);
    }
  }
  switch (nt) {
    case 4:
      return MaxAbsScalar<4>(cb, sb, n, r, out);
    case 3:
      return MaxAbsScalar<3>(cb, sb, n, r, out);
    case 2:
      return MaxAbsScalar<2>(cb, sb, n, r, out);
    default:
      return MaxAbsScalar<1>(cb, sb, n, r, out);
  }
}

// ---------------------------------------------------------------------------
// The most violated candidates of one target, kept spatially apart.
struct Violator {
  double value;
  int i, k, p;
};

class DiverseTop {
 public:
  DiverseTop(int capacity, int radius_i, int radius_k) : cap_(capacity), ri_(radius_i), rk_(radius_k) {}
  double threshold(double floor) const { return int(v_.size()) < cap_ ? floor : std::max(floor, min_value_); }
  void Insert(const Violator& x) {
    for (auto& e : v_)
      if (e.p == x.p && std::abs(e.i - x.i) <= ri_ && std::abs(e.k - x.k) <= rk_) {
        if (x.value > e.value) e = x, Refresh();
        return;
      }
    if (int(v_.size()) < cap_)
      v_.push_back(x);
    else {
      auto it = std::min_element(v_.begin(), v_.end(), [](auto& a, auto& b) { return a.value < b.value; });
      if (x.value <= it->value) return;
      *it = x;
    }
    Refresh();
  }
  const std::vector<Violator>& items() const { return v_; }
  void clear() { v_.clear(), min_value_ = 0; }

 private:
  void Refresh() {
    min_value_ = std::numeric_limits<double>::infinity();
    for (auto& e : v_) min_value_ = std::min(min_value_, e.value);
  }
  int cap_, ri_, rk_;
  std::vector<Violator> v_;
  double min_value_ = 0;
};

// ---------------------------------------------------------------------------
// The shared pool of candidates with their exact regressors.
struct Pool {
  std::vector<Candidate> cand;
  std::vector<double> F;  // row-major P×18: F[18 j + i] = f̄_j(i)
  std::unordered_map<uint64_t, int> index;
  static uint64_t Key(int i, int k, int p) {
    return (uint64_t(uint32_t(i)) << 34) | (uint64_t(uint32_t(k)) << 2) | uint64_t(p);
  }
  int size() const { return int(cand.size()); }
  Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, kNumParameters, Eigen::RowMajor>> Matrix() const {
    return {F.data(), Eigen::Index(cand.size()), kNumParameters};
  }
  Eigen::Map<const Vector18> Column(int j) const { return Eigen::Map<const Vector18>(F.data() + 18 * size_t(j)); }
  // Adds a candidate (once); returns its index in the pool.
  int Add(const Grid& grid, const Eigen::Matrix3d& Q, int i, int k, int p) {
    const auto [it, inserted] = index.emplace(Key(i, k, p), size());
    if (!inserted) return it->second;
    cand.push_back({i, k, p});
    const Vector18 f = Regressor(Q, grid.alpha.Value(i) * kDegToRad, grid.beta.Value(k) * kDegToRad, p);
    F.insert(F.end(), f.data(), f.data() + kNumParameters);
    return it->second;
  }
};

// ---------------------------------------------------------------------------
// The restricted LP: a primal simplex with free weights and |w| costs.
struct TargetState {
  std::array<int, kNumParameters> basis{};
  std::array<double, kNumParameters> sign{};
  Vector18 w = Vector18::Zero();
  Vector18 lambda = Vector18::Zero();
  int iterations = 0;
  int rounds = 0;
  bool failed = false;
  bool done = false;
  double max_dot = 0;  // last full pricing: max_j |f̄_jᵀλ|
  std::string failure;
};

// Relative restricted duality gap at which the pool LP counts as solved.
constexpr double kPoolGap = 1e-13;
// ... and at which a level of the grid counts as priced out.
constexpr double kGridGap = 1e-12;

// Returns false when the iteration limit is hit or the basis becomes singular.
bool SimplexOnPool(const Pool& pool, const Vector18& a, double tol, TargetState& st) {
  const auto F = pool.Matrix();
  const int P = pool.size();
  std::vector<char> basic(P, 0);
  Eigen::VectorXd v(P);
  Matrix18 B;
  struct Break {
    double t, du;
    int i;
  };
  std::vector<Break> br;
  br.reserve(kNumParameters);
  int degenerate_run = 0;
  double best_obj = std::numeric_limits<double>::infinity();
  int stall = 0;
  for (int it = 0;; ++it) {
    if (it > 20000) {
      st.failure = "simplex iteration limit on the pool";
      return false;
    }
    for (int i = 0; i < kNumParameters; ++i) B.col(i) = pool.Column(st.basis[i]);
    Eigen::PartialPivLU<Matrix18> lu(B);
    st.w = lu.solve(a);
    if (!st.w.allFinite() || (B * st.w - a).cwiseAbs().maxCoeff() > 1e-8 * (1 + a.cwiseAbs().maxCoeff())) {
      st.failure = "singular basis";
      return false;
    }
    const double wscale = std::max(1.0, st.w.cwiseAbs().maxCoeff());
    Vector18 s;
    for (int i = 0; i < kNumParameters; ++i) {
      if (std::abs(st.w(i)) > 1e-13 * wscale) st.sign[i] = st.w(i) > 0 ? 1.0 : -1.0;
      s(i) = st.sign[i];
    }
    st.lambda = lu.transpose().solve(s);
    v.noalias() = F * st.lambda;
    for (int i = 0; i < kNumParameters; ++i) basic[st.basis[i]] = 1;
    int enter = -1;
    double best = 1.0 + tol;
    if (degenerate_run < 50) {
      for (int j = 0; j < P; ++j)
        if (!basic[j] && std::abs(v(j)) > best) best = std::abs(v(j)), enter = j;
    } else {  // Bland-like: the first improving column breaks cycles
      for (int j = 0; j < P; ++j)
        if (!basic[j] && std::abs(v(j)) > best) {
          enter = j;
          break;
        }
    }
    for (int i = 0; i < kNumParameters; ++i) basic[st.basis[i]] = 0;
    if (enter < 0) return true;
    // Optimal to rounding on the pool: the restricted duality gap
    // Σ|w| − aᵀλ / max|v| is already below what the certificate needs, and
    // pivoting further only trades rounding noise (bases of nearly parallel
    // neighbouring columns).
    const double obj = st.w.cwiseAbs().sum();
    const double vmax = std::max(best, v.cwiseAbs().maxCoeff());
    if (obj > 0 && obj - a.dot(st.lambda) / vmax <= kPoolGap * obj) return true;
    if (obj < best_obj * (1 - 1e-14))
      best_obj = obj, stall = 0;
    else if (++stall > 500)
      return true;  // the certificate decides
    ++st.iterations;
    const double d = v(enter) > 0 ? 1.0 : -1.0;
    const Vector18 u = lu.solve(pool.Column(enter).eval());
    // w_B(t) = w − t d u; basic i moves toward zero when sign_i · d · u_i > 0.
    br.clear();
    for (int i = 0; i < kNumParameters; ++i) {
      const double du = d * u(i);
      if (st.sign[i] * du > 1e-12 * std::max(1.0, u.cwiseAbs().maxCoeff()))
        br.push_back({std::abs(st.w(i)) / std::abs(du), std::abs(du), i});
    }
    std::sort(br.begin(), br.end(), [](const Break& x, const Break& y) { return x.t < y.t; });
    double slope = 1.0 - std::abs(v(enter));
    int m = -1;
    for (int q = 0; q < int(br.size()); ++q) {
      slope += 2 * br[q].du;
      if (slope >= 0) {
        m = q;
        break;
      }
    }
    if (m < 0) {  // cannot happen in exact arithmetic (Σ|w| ≥ 0); numerical trouble
      st.failure = "ratio test found no leaving column";
      return false;
    }
    // Among ties at t*, the largest pivot leaves.
    const double tstar = br[m].t;
    int leave_q = m;
    for (int q = 0; q < int(br.size()) && br[q].t <= tstar * (1 + 1e-9) + 1e-14; ++q)
      if (br[q].du > br[leave_q].du) leave_q = q;
    for (int q = 0; q < int(br.size()); ++q)
      if (q != leave_q && br[q].t < tstar * (1 - 1e-12)) st.sign[br[q].i] = -st.sign[br[q].i];
    const int r = br[leave_q].i;
    st.basis[r] = enter;
    st.sign[r] = d;
    degenerate_run = tstar <= 1e-15 ? degenerate_run + 1 : 0;
  }
}

// Above this many candidates the Clp fallback is not attempted (memory).
constexpr long kMaxFallbackCandidates = 4000000;

// ---------------------------------------------------------------------------
class FastSolver : public GuaranteedSolver {
 public:
  explicit FastSolver(SolverOptions options) : options_(std::move(options)) {}

  std::vector<TargetSolution> SolveAll(const AdmissibleSet& set, const std::vector<Target>& targets) override {
    const Factored f = internal::Factor(set.Q);
    const Tables t = internal::MakeTables(set.grid);
    const Runs runs = internal::RunsOfSet(set, f, t);
    return Solve(set.grid, set.Q, set.bounds, f, t, runs, targets, &set);
  }

  std::vector<TargetSolution> SolveGrid(const Grid& grid, const Eigen::Matrix3d& Q, const SignBounds& bounds,
                                        const std::vector<Target>& targets, GridSolveInfo& info) override {
    const auto t0 = Clock::now();
    const Factored f = internal::Factor(Q);
    const Tables t = internal::MakeTables(grid);
    const Runs runs = internal::AdmissibleRuns(grid, Q, bounds, f, t);
    info.admissible_seconds = Since(t0);
    info.candidates = runs.total();
    info.per_group = runs.per_group;
    for (int p = 0; p < 3; ++p)
      if (runs.per_group[p] == 0) return {};
    return Solve(grid, Q, bounds, f, t, runs, targets, nullptr);
  }

 private:
  // Level tables: cos/sin of β at indices k ≡ 0 (mod stride).
  struct Level {
    int stride;
    std::vector<double> cb, sb;
  };

  std::vector<TargetSolution> Solve(const Grid& grid, const Eigen::Matrix3d& Q, const SignBounds& bounds,
                                    const Factored& f, const Tables& tab, const Runs& runs,
                                    const std::vector<Target>& targets, const AdmissibleSet* given) {
    const auto t_start = Clock::now();
    const int na = runs.na, nb = runs.nb;
    const int T = int(targets.size());
    std::vector<TargetSolution> out(T);
    for (int k = 0; k < T; ++k) out[k].target = targets[k];
    if (T == 0) return out;

    // Strides: the coarsest level has about kInitialPoints grid points.
    constexpr double kInitialPoints = 1500;
    std::vector<int> strides{1};
    while (double(na) * nb / (double(strides.back()) * strides.back()) > kInitialPoints * 16 &&
           strides.back() * 4 < std::max(na, nb))
      strides.push_back(strides.back() * 4);
    int top = strides.back();
    while (double(na) * nb / (double(top) * top) > kInitialPoints && top * 2 < std::max(na, nb)) top *= 2;
    if (top != strides.back()) strides.push_back(top);
    std::reverse(strides.begin(), strides.end());

    std::vector<Level> levels;
    for (int s : strides) {
      Level L{s, {}, {}};
      for (int k = 0; k < nb; k += s) L.cb.push_back(tab.cb[k]), L.sb.push_back(tab.sb[k]);
      levels.push_back(std::move(L));
    }

    // Initial pool: every admissible candidate of the coarsest level; if its
    // regressors do not span all 18 dimensions, try finer levels.
    Pool pool;
    std::array<int, kNumParameters> initial_basis{};
    bool have_basis = false;
    size_t first_level = 0;
    for (; first_level < levels.size() && !have_basis; ++first_level) {
      const int s = levels[first_level].stride;
      if (runs.total() / (double(s) * s) > 300000) break;
      for (int i = 0; i < na; i += s)
        for (int64_t q = runs.row_start[i]; q < runs.row_start[i + 1]; ++q) {
          const Run& r = runs.runs[q];
          for (int k = (r.k0 + s - 1) / s * s; k < r.k1; k += s) pool.Add(grid, Q, i, k, r.group);
        }
      if (pool.size() < kNumParameters) continue;
      Eigen::MatrixXd Ft = pool.Matrix().transpose();
      Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(Ft);
      qr.setThreshold(1e-10);
      if (qr.rank() == kNumParameters) {
        for (int i = 0; i < kNumParameters; ++i) initial_basis[i] = int(qr.colsPermutation().indices()(i));
        have_basis = true;
      }
    }
    if (!have_basis)
      return Fallback(grid, Q, bounds, targets, given, out, "the candidates do not span all 18 parameters");
    first_level = std::min(first_level - 1, levels.size() - 1);

    std::vector<Vector18> perturbed(T);
    for (int k = 0; k < T; ++k) {
      uint64_t x = 0x9e3779b97f4a7c15ull * uint64_t(k + 1);
      const double scale = 1e-10 * std::max(1.0, targets[k].a.cwiseAbs().maxCoeff());
      for (int i = 0; i < kNumParameters; ++i) {
        x ^= x << 13, x ^= x >> 7, x ^= x << 17;  // xorshift: deterministic
        perturbed[k](i) = targets[k].a(i) + scale * (0.5 + double(x >> 11) * 0x1.0p-53) * ((x & 1) ? 1 : -1);
      }
    }
    std::vector<TargetState> st(T);
    for (auto& s : st) {
      s.basis = initial_basis;
      s.sign.fill(1.0);
    }

    const double tol = options_.fast_pricing_tolerance;
    std::vector<double> r(3 * 4), mx(4);
    long pricing_passes = 0;
    for (size_t li = first_level; li < levels.size(); ++li) {
      const Level& L = levels[li];
      const int s = L.stride;
      const bool last = li + 1 == levels.size();
      // Diversity radius and neighbourhood in grid-index units at this level.
      const int radius = 2 * s;
      std::vector<int> active;
      for (int k = 0; k < T; ++k)
        if (!st[k].failed) active.push_back(k);
      for (int round = 0; !active.empty(); ++round) {
        if (round > 200) {
          for (int k : active) st[k].failed = true, st[k].failure = "column generation did not converge in 200 rounds";
          break;
        }
        // 1. Restricted LPs.
        // The right-hand side is perturbed by ~1e-10 so that no basic weight
        // is exactly zero (the optimal supports have far fewer than 18 points:
        // the unperturbed LP is highly degenerate and Dantzig pivoting stalls);
        // a clean-up pass on the true right-hand side follows from the
        // perturbed optimal basis, usually without a pivot.
        for (int k : active) {
          if (!SimplexOnPool(pool, perturbed[k], tol, st[k]) || !SimplexOnPool(pool, targets[k].a, tol, st[k]))
            st[k].failed = true;
          ++st[k].rounds;
        }
        active.erase(std::remove_if(active.begin(), active.end(), [&](int k) { return st[k].failed; }), active.end());
        if (active.empty()) break;
        // 2. One streaming pricing pass over this level for all active targets.
        ++pricing_passes;
        const int A = int(active.size());
        std::vector<double> best(A, 0.0);
        std::vector<DiverseTop> top(A, DiverseTop(12, radius, radius));
        // C matrices per active target, group, sign.
        std::vector<std::array<std::array<Coef, 2>, 3>> C(A);
        for (int q = 0; q < A; ++q)
          for (int p = 0; p < 3; ++p)
            for (int m = 0; m < 2; ++m) C[q][p][m] = DotCoef(f, st[active[q]].lambda, p, m);
        std::vector<double> rows(size_t(A) * 3 * 2 * 3);  // per target, group, sign: (r0, r1, r2)
        const int chunk = std::max(16, int(L.cb.size()) / 24);
        for (int i = 0; i < na; i += s) {
          const double ca = tab.ca[i], sa = tab.sa[i];
          for (int q = 0; q < A; ++q)
            for (int p = 0; p < 3; ++p)
              for (int m = 0; m < 2; ++m) {
                const Eigen::RowVector3d rr = RowOf(C[q][p][m], ca, sa);
                double* o = &rows[((q * 3 + p) * 2 + m) * 3];
                o[0] = rr(0), o[1] = rr(1), o[2] = rr(2);
              }
          for (int64_t ri = runs.row_start[i]; ri < runs.row_start[i + 1]; ++ri) {
            const Run& run = runs.runs[ri];
            const int lk0 = (run.k0 + s - 1) / s, lk1 = (run.k1 + s - 1) / s;  // level indices [lk0, lk1)
            for (int c0 = lk0; c0 < lk1; c0 += chunk) {
              const int n = std::min(chunk, lk1 - c0);
              for (int q0 = 0; q0 < A; q0 += 4) {
                const int nt = std::min(4, A - q0);
                for (int tq = 0; tq < nt; ++tq) {
                  const double* o = &rows[(((q0 + tq) * 3 + run.group) * 2 + run.minus) * 3];
                  r[3 * tq] = o[0], r[3 * tq + 1] = o[1], r[3 * tq + 2] = o[2];
                }
                MaxAbs(nt, L.cb.data() + c0, L.sb.data() + c0, n, r.data(), mx.data());
                for (int tq = 0; tq < nt; ++tq) {
                  const int q = q0 + tq;
                  best[q] = std::max(best[q], mx[tq]);
                  if (mx[tq] > top[q].threshold(1.0 + tol)) {
                    const double* o = &r[3 * tq];
                    int arg = c0;
                    double av = -1;
                    for (int kk = c0; kk < c0 + n; ++kk) {
                      const double val = std::abs(o[0] + o[1] * L.cb[kk] + o[2] * L.sb[kk]);
                      if (val > av) av = val, arg = kk;
                    }
                    top[q].Insert({av, i, arg * s, run.group});
                  }
                }
              }
            }
          }
        }
        // 3. Converged targets leave; the others' violators (and their
        // neighbours at this level) join the pool.
        std::vector<int> still;
        const int pool_before = pool.size();  // columns the restricted LPs of this round saw
        for (int q = 0; q < A; ++q) {
          TargetState& ts = st[active[q]];
          ts.max_dot = best[q];
          const double obj = ts.w.cwiseAbs().sum();
          if (best[q] <= 1.0 + tol || obj - targets[active[q]].a.dot(ts.lambda) / best[q] <= kGridGap * obj) {
            if (last) ts.done = true;
            continue;
          }
          int added = 0;
          for (const auto& v : top[q].items())
            for (int di = -1; di <= 1; ++di)
              for (int dk = -1; dk <= 1; ++dk) {
                const int ii = v.i + di * s, kk = v.k + dk * s;
                if (ii < 0 || ii >= na || kk < 0 || kk >= nb) continue;
                // The runs are exactly the admissible set (or the given set).
                if ((di != 0 || dk != 0) && !InRuns(runs, ii, kk, v.p)) continue;
                added += pool.Add(grid, Q, ii, kk, v.p) >= pool_before;
              }
          if (added == 0) {
            // Every violator is already in the pool: the restricted optimum's
            // own tolerance; accept when the certificate closes anyway.
            if (obj - targets[active[q]].a.dot(ts.lambda) / best[q] <= 1e-2 * options_.optimality_tolerance * obj) {
              if (last) ts.done = true;
              continue;
            }
            ts.failed = true;
            ts.failure = "pricing found violated candidates that are already in the pool";
            if (debug_)
              for (const auto& v : top[q].items()) {
                const Vector18 fe =
                    Regressor(Q, grid.alpha.Value(v.i) * kDegToRad, grid.beta.Value(v.k) * kDegToRad, v.p);
                std::fprintf(stderr, "viol %s i %d k %d p %d priced %.6f exact %.6f stride %d\n",
                             targets[active[q]].name.c_str(), v.i, v.k, v.p, v.value, std::abs(fe.dot(ts.lambda)), s);
              }
            continue;
          }
          still.push_back(active[q]);
        }
        active = std::move(still);
      }
    }

    // Results: polish on the basis exactly as the Clp path does.
    AdmissibleSet sub;
    sub.grid = grid;
    sub.Q = Q;
    sub.bounds = bounds;
    std::vector<int> fallback;
    for (int k = 0; k < T; ++k) {
      TargetSolution& sol = out[k];
      TargetState& s = st[k];
      if (!s.done) {
        fallback.push_back(k);
        continue;
      }
      sub.candidates.clear();
      std::vector<double> w;
      for (int i = 0; i < kNumParameters; ++i) {
        sub.candidates.push_back(pool.cand[s.basis[i]]);
        w.push_back(s.w(i));
      }
      sol.lp_objective = s.w.cwiseAbs().sum();
      internal::FinishSolution(sub, w, options_, sol);
      sol.dual = s.lambda;
      sol.lower_bound = s.max_dot > 0 ? targets[k].a.dot(s.lambda) / s.max_dot : 0.0;
      sol.optimality_gap =
          sol.guaranteed_error > 0 ? (sol.guaranteed_error - sol.lower_bound) / sol.guaranteed_error : 0.0;
      sol.iterations = s.iterations;
      sol.message = fmt::format(
          "fast column generation: {} rounds, {} simplex iterations, pool {} of {} candidates, "
          "certified by pricing every candidate (max |f'lambda| = 1 {:+.1e})",
          s.rounds, s.iterations, pool.size(), runs.total(), s.max_dot - 1.0);
      if (sol.optimality_gap <= options_.optimality_tolerance && sol.max_residual < 1e-8) {
        sol.status = SolveStatus::kOptimal;
      } else {
        if (s.failure.empty()) s.failure = "certificate gap " + std::to_string(sol.optimality_gap);
        fallback.push_back(k);
      }
    }
    const double shared = Since(t_start) / T;
    for (auto& sol : out) sol.seconds = shared;  // one shared computation, split evenly
    if (debug_) {
      std::fprintf(stderr, "fast: %zu levels (top stride %d), pool %d, %ld pricing passes, %.3f s\n", levels.size(),
                   levels[first_level].stride, pool.size(), pricing_passes, Since(t_start));
      for (int k = 0; k < T; ++k)
        std::fprintf(stderr, "  %-24s rounds %3d iterations %5d max_dot-1 %+.2e %s\n", targets[k].name.c_str(),
                     st[k].rounds, st[k].iterations, st[k].max_dot - 1, st[k].failure.c_str());
    }
    if (!fallback.empty() && runs.total() > kMaxFallbackCandidates && !given) {
      // Materialising this grid for Clp would take gigabytes: report instead.
      for (int k : fallback) {
        out[k].status = SolveStatus::kFailed;
        out[k].message = "fast solver: " + st[k].failure + " (no Clp fallback on a grid of " +
                         std::to_string(runs.total()) + " candidates; use a coarser grid or solver.kind: clp)";
      }
      fallback.clear();
    }
    if (!fallback.empty()) {
      std::vector<Target> rest;
      for (int k : fallback) rest.push_back(targets[k]);
      std::vector<TargetSolution> tmp(rest.size());
      Fallback(grid, Q, bounds, rest, given, tmp, "");
      for (size_t q = 0; q < fallback.size(); ++q) {
        tmp[q].message = "fast solver: " + st[fallback[q]].failure + "; Clp reference: " + tmp[q].message;
        out[fallback[q]] = tmp[q];
      }
    }
    return out;
  }

  static bool InRuns(const Runs& runs, int i, int k, int p) {
    for (int64_t q = runs.row_start[i]; q < runs.row_start[i + 1]; ++q) {
      const Run& r = runs.runs[q];
      if (r.group == p && k >= r.k0 && k < r.k1) return true;
    }
    return false;
  }

  std::vector<TargetSolution> Fallback(const Grid& grid, const Eigen::Matrix3d& Q, const SignBounds& bounds,
                                       const std::vector<Target>& targets, const AdmissibleSet* given,
                                       std::vector<TargetSolution>& out, const std::string& why) {
    SolverOptions clp = options_;
    clp.kind = SolverKind::kClp;
    std::vector<TargetSolution> res;
    if (given) {
      res = MakeSolver(clp)->SolveAll(*given, targets);
    } else {
      const AdmissibleSet set = BuildAdmissibleSet(grid, Q, bounds);
      res = MakeSolver(clp)->SolveAll(set, targets);
    }
    for (size_t k = 0; k < res.size(); ++k) {
      if (!why.empty()) res[k].message = "fast solver: " + why + "; Clp reference: " + res[k].message;
      out[k] = res[k];
    }
    return out;
  }

  SolverOptions options_;
  const bool debug_ = std::getenv("STANDCAL_FAST_DEBUG") != nullptr;  // per-target statistics on stderr
};

}  // namespace

std::unique_ptr<GuaranteedSolver> MakeFastSolver(const SolverOptions& options) {
  return std::make_unique<FastSolver>(options);
}

}  // namespace standcal::estimator
