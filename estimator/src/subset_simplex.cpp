// The dense simplex of the exchange's subset LPs: see subset_simplex.hpp.
#include "subset_simplex.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace standcal::estimator::internal {

namespace {

constexpr int kMaxIterations = 2000;
constexpr int kDegenerateRun = 50;  // degenerate pivots before Bland's rule
constexpr double kEnter = 1e-11;    // a column enters when |g_jᵀλ| > c_j (1 + kEnter)
constexpr double kGap = 1e-13;      // restricted duality gap at which the LP counts as solved

// Replaces the basis slots whose column is not offered (slot[r] < 0) by
// elastic columns that keep the basis nonsingular: Gram–Schmidt over the
// surviving columns, then, per missing slot, the unit vector with the
// largest component outside their span.
void CompleteWithElastic(const double* G, int n, std::array<int, kNumParameters>& slot, SubsetBasis& basis) {
  Eigen::Matrix<double, kNumParameters, kNumParameters> Qb;
  int m = 0;
  auto add = [&](Vector18 v) {
    for (int q = 0; q < m; ++q) v -= Qb.col(q).dot(v) * Qb.col(q);
    for (int q = 0; q < m; ++q) v -= Qb.col(q).dot(v) * Qb.col(q);  // twice is enough (Kahan–Parlett)
    const double norm = v.norm();
    if (norm < 1e-9) return false;
    Qb.col(m++) = v / norm;
    return true;
  };
  for (int r = 0; r < kNumParameters; ++r) {
    if (slot[size_t(r)] < 0) continue;
    Vector18 v;
    if (slot[size_t(r)] < n)
      v = Eigen::Map<const Vector18>(G + size_t(kNumParameters) * size_t(slot[size_t(r)]));
    else
      v = Vector18::Unit(slot[size_t(r)] - n);
    if (!add(v)) slot[size_t(r)] = -1;  // dependent on the others (cannot happen for a former basis)
  }
  for (int r = 0; r < kNumParameters; ++r) {
    if (slot[size_t(r)] >= 0) continue;
    int best = -1;
    double best_norm = -1;
    for (int i = 0; i < kNumParameters; ++i) {
      Vector18 v = Vector18::Unit(i);
      for (int q = 0; q < m; ++q) v -= Qb.col(q).dot(v) * Qb.col(q);
      if (v.norm() > best_norm) best_norm = v.norm(), best = i;
    }
    add(Vector18::Unit(best));
    slot[size_t(r)] = n + best;
    basis.id[size_t(r)] = -1 - best;
    basis.sign[size_t(r)] = 1.0;
  }
}

}  // namespace

SubsetLpResult SolveSubsetLp(const double* G, const int* ids, int n, const Vector18& a, double M, SubsetBasis& basis) {
  SubsetLpResult res;
  const Eigen::Map<const Eigen::Matrix<double, kNumParameters, Eigen::Dynamic>> Gm(G, kNumParameters, n);
  thread_local Eigen::VectorXd v;
  thread_local std::vector<char> basic;
  v.resize(n);
  basic.assign(size_t(n) + kNumParameters, 0);

  // Column index of each basis slot: [0, n) the caller's, n + i elastic i.
  std::array<int, kNumParameters> slot;
  bool missing = false;
  for (int r = 0; r < kNumParameters; ++r) {
    const int id = basis.id[size_t(r)];
    slot[size_t(r)] = id < 0 ? n + (-1 - id) : -1;
    if (id >= 0)
      for (int c = 0; c < n; ++c)
        if (ids[c] == id) {
          slot[size_t(r)] = c;
          break;
        }
    missing = missing || slot[size_t(r)] < 0;
  }
  if (missing) CompleteWithElastic(G, n, slot, basis);

  auto column = [&](int c) -> Vector18 {
    return c < n ? Vector18(Eigen::Map<const Vector18>(G + size_t(kNumParameters) * size_t(c))) : Vector18::Unit(c - n);
  };
  auto cost = [&](int c) { return c < n ? 1.0 : M; };

  Matrix18 B;
  Vector18 w, cb;
  struct Break {
    double t, du, rise;  // where basic r reaches zero, |Δw_r| per unit step, the slope's rise there / 2
    int r;
  };
  std::array<Break, kNumParameters> br;
  int degenerate = 0;
  bool reset = false;
  for (int it = 0;; ++it) {
    if (it > kMaxIterations) break;
    for (int r = 0; r < kNumParameters; ++r) B.col(r) = column(slot[size_t(r)]);
    const Eigen::PartialPivLU<Matrix18> lu(B);
    w = lu.solve(a);
    if (!w.allFinite() || (B * w - a).cwiseAbs().maxCoeff() > 1e-9 * (1 + a.cwiseAbs().maxCoeff())) {
      // Singular (cannot happen in exact arithmetic): once from the elastic basis.
      if (reset) break;
      reset = true;
      basis = SubsetBasis();
      for (int r = 0; r < kNumParameters; ++r) slot[size_t(r)] = n + r;
      continue;
    }
    const double wscale = std::max(1.0, w.cwiseAbs().maxCoeff());
    for (int r = 0; r < kNumParameters; ++r) {
      if (std::abs(w(r)) > 1e-13 * wscale) basis.sign[size_t(r)] = w(r) > 0 ? 1.0 : -1.0;
      cb(r) = cost(slot[size_t(r)]) * basis.sign[size_t(r)];
    }
    const Vector18 lambda = lu.transpose().solve(cb);
    v.noalias() = Gm.transpose() * lambda;
    for (int r = 0; r < kNumParameters; ++r) basic[size_t(slot[size_t(r)])] = 1;
    // Entering column: the largest relative violation |g_jᵀλ|/c_j − 1
    // (Dantzig), or the first one after a run of degenerate pivots (Bland).
    int enter = -1;
    double best = kEnter, dual_scale = 1.0;
    const bool bland = degenerate >= kDegenerateRun;
    for (int c = 0; c < n + kNumParameters; ++c) {
      const double x = c < n ? std::abs(v(c)) : std::abs(lambda(c - n)) / M;
      dual_scale = std::max(dual_scale, x);
      if (basic[size_t(c)] || x - 1.0 <= best) continue;
      best = x - 1.0, enter = c;
      if (bland) break;
    }
    for (int r = 0; r < kNumParameters; ++r) basic[size_t(slot[size_t(r)])] = 0;
    double obj = 0, elastic = 0;
    for (int r = 0; r < kNumParameters; ++r) {
      obj += cost(slot[size_t(r)]) * std::abs(w(r));
      if (slot[size_t(r)] >= n) elastic += std::abs(w(r));
    }
    // Optimal: no column improves, or the restricted duality gap (weak
    // duality with λ scaled to feasibility) is at rounding level.
    if (enter < 0 || obj - a.dot(lambda) / dual_scale <= kGap * std::max(obj, 1e-300)) {
      res.ok = true;
      res.value = obj;
      res.elastic = elastic;
      res.lambda = lambda;
      res.weight = w;
      res.iterations = it;
      return res;
    }
    const double venter = enter < n ? v(enter) : lambda(enter - n);
    const double d = venter > 0 ? 1.0 : -1.0;
    const Vector18 u = lu.solve(column(enter));
    // w_B(t) = w − t d u: basic r moves toward zero when sign_r · d · u_r > 0;
    // crossing it raises the slope (initially c_enter − |venter| < 0) by 2 c_r |d u_r|.
    const double uscale = std::max(1.0, u.cwiseAbs().maxCoeff());
    int nb = 0;
    for (int r = 0; r < kNumParameters; ++r) {
      const double du = d * u(r);
      if (basis.sign[size_t(r)] * du > 1e-12 * uscale)
        br[size_t(nb++)] = {std::abs(w(r)) / std::abs(du), std::abs(du), std::abs(du) * cost(slot[size_t(r)]), r};
    }
    std::sort(br.begin(), br.begin() + nb, [](const Break& x, const Break& y) { return x.t < y.t; });
    double slope = cost(enter) - std::abs(venter);
    int m = -1;
    for (int q = 0; q < nb; ++q) {
      slope += 2 * br[size_t(q)].rise;
      if (slope >= 0) {
        m = q;
        break;
      }
    }
    if (m < 0) break;  // unbounded: impossible with non-negative costs; numerical trouble
    const double tstar = br[size_t(m)].t;
    int leave = m;  // among ties at t*, the largest pivot leaves
    for (int q = 0; q < nb && br[size_t(q)].t <= tstar * (1 + 1e-9) + 1e-14; ++q)
      if (br[size_t(q)].du > br[size_t(leave)].du) leave = q;
    for (int q = 0; q < nb; ++q)
      if (q != leave && br[size_t(q)].t < tstar * (1 - 1e-12))
        basis.sign[size_t(br[size_t(q)].r)] = -basis.sign[size_t(br[size_t(q)].r)];
    const int r = br[size_t(leave)].r;
    slot[size_t(r)] = enter;
    basis.id[size_t(r)] = enter < n ? ids[enter] : -1 - (enter - n);
    basis.sign[size_t(r)] = d;
    degenerate = tstar <= 1e-15 ? degenerate + 1 : 0;
  }
  basis = SubsetBasis();
  return res;
}

}  // namespace standcal::estimator::internal
