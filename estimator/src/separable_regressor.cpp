// The separable form of the regressors and the admissible runs: see separable_regressor.hpp.
#include "separable_regressor.hpp"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <tuple>

namespace standcal::estimator::internal {

Factored Factor(const Eigen::Matrix3d& Q) {
  auto E = [](int a, int b, double v) {
    Coef c = Coef::Zero();
    c(a, b) = v;
    return c;
  };
  // m = (sα sβ, sα cβ, cα)
  const std::array<Coef, 3> m = {E(2, 2, 1), E(2, 1, 1), E(1, 0, 1)};
  // H columns: h_κ = (−cβ, sβ, 0), h_2 = (−cα sβ, −cα cβ, sα), h_ε = (−cα cβ, cα sβ, 0)
  std::array<std::array<Coef, 3>, 3> H;  // H[m][k]
  H[0] = {E(0, 1, -1), E(1, 2, -1), E(1, 1, -1)};
  H[1] = {E(0, 2, 1), E(1, 1, -1), E(1, 2, 1)};
  H[2] = {Coef::Zero(), E(2, 0, 1), Coef::Zero()};
  Factored f;
  for (int j = 0; j < 3; ++j) {
    f.M[j] = Coef::Zero();
    for (int mm = 0; mm < 3; ++mm) f.M[j] += Q(j, mm) * m[mm];
  }
  for (int p = 0; p < 3; ++p)
    for (int k = 0; k < 3; ++k) {
      f.QH[p][k] = Coef::Zero();
      for (int mm = 0; mm < 3; ++mm) f.QH[p][k] += Q(p, mm) * H[mm][k];
    }
  return f;
}

Coef DotCoef(const Factored& f, const Vector18& lambda, int p, int minus) {
  Coef c = Coef::Zero();
  for (int k = 0; k < 3; ++k) c += lambda(k) * f.QH[p][k];
  for (int j = 0; j < 3; ++j) {
    const int idx = j == p ? ScaleIndex(p, minus == 0) : OffDiagonalIndex(p, j);
    c += lambda(idx) * f.M[j];
  }
  c(0, 0) += lambda(BiasIndex(p));
  return c;
}

Tables MakeTables(const Grid& grid) {
  Tables t;
  const int na = grid.alpha.Count(), nb = grid.beta.Count();
  t.ca.resize(na), t.sa.resize(na), t.cb.resize(nb), t.sb.resize(nb);
  for (int i = 0; i < na; ++i) {
    const double a = grid.alpha.Value(i) * kDegToRad;
    t.ca[i] = std::cos(a), t.sa[i] = std::sin(a);
  }
  for (int k = 0; k < nb; ++k) {
    const double b = grid.beta.Value(k) * kDegToRad;
    t.cb[k] = std::cos(b), t.sb[k] = std::sin(b);
  }
  return t;
}

bool ExactPlus(const Eigen::Matrix3d& Q, const Grid& grid, int i, int k, int p) {
  const Eigen::Vector3d M = Q * NominalForce(grid.alpha.Value(i) * kDegToRad, grid.beta.Value(k) * kDegToRad);
  return M(p) >= 0;
}

Runs AdmissibleRuns(const Grid& grid, const Eigen::Matrix3d& Q, const SignBounds& bounds, const Factored& f,
                    const Tables& t) {
  Runs r;
  r.na = grid.alpha.Count(), r.nb = grid.beta.Count();
  r.row_start.assign(size_t(r.na) + 1, 0);
  const int nb = r.nb;
  std::vector<double> M[3], QH[3][3];
  for (auto& v : M) v.resize(nb);
  bool need_qh[3];
  for (int k = 0; k < 3; ++k) need_qh[k] = bounds.v_max(k) != 0.0;
  for (auto& row : QH)
    for (auto& v : row) v.resize(nb);
  std::vector<int8_t> state(nb);  // -1 not admissible, 0 admissible with M_p ≥ 0, 1 with M_p < 0
  for (int i = 0; i < r.na; ++i) {
    const double ca = t.ca[i], sa = t.sa[i];
    for (int j = 0; j < 3; ++j) {
      const Eigen::RowVector3d c = RowOf(f.M[j], ca, sa);
      for (int k = 0; k < nb; ++k) M[j][k] = c(0) + c(1) * t.cb[k] + c(2) * t.sb[k];
    }
    for (int p = 0; p < 3; ++p)
      for (int kk = 0; kk < 3; ++kk)
        if (need_qh[kk]) {
          const Eigen::RowVector3d c = RowOf(f.QH[p][kk], ca, sa);
          for (int k = 0; k < nb; ++k) QH[p][kk][k] = c(0) + c(1) * t.cb[k] + c(2) * t.sb[k];
        }
    for (int p = 0; p < 3; ++p) {
      for (int k = 0; k < nb; ++k) {
        double s = 0;
        for (int kk = 0; kk < 3; ++kk)
          if (need_qh[kk]) s += std::abs(QH[p][kk][k]) * bounds.v_max(kk);
        for (int j = 0; j < 3; ++j)
          if (j != p) s += std::abs(M[j][k]) * bounds.u_max(p, j);
        double margin = std::abs(M[p][k]) - s;
        if (std::abs(margin - kMinSignMargin) < 1e-10)  // too close to call: the exact test decides
          margin = SignMargin(Q, bounds, grid.alpha.Value(i) * kDegToRad, grid.beta.Value(k) * kDegToRad, p);
        if (!(margin > kMinSignMargin)) {
          state[k] = -1;
        } else {
          bool plus = M[p][k] >= 0;
          if (std::abs(M[p][k]) < 1e-10) plus = ExactPlus(Q, grid, i, k, p);
          state[k] = plus ? 0 : 1;
        }
      }
      for (int k = 0; k < nb;) {
        if (state[k] < 0) {
          ++k;
          continue;
        }
        int e = k + 1;
        while (e < nb && state[e] == state[k]) ++e;
        r.runs.push_back({k, e, int8_t(p), state[k]});
        r.per_group[p] += e - k;
        k = e;
      }
    }
    r.row_start[i + 1] = int64_t(r.runs.size());
  }
  return r;
}

Runs RunsOfSet(const AdmissibleSet& set, const Factored& f, const Tables& t) {
  Runs r;
  r.na = set.grid.alpha.Count(), r.nb = set.grid.beta.Count();
  r.row_start.assign(size_t(r.na) + 1, 0);
  std::vector<Candidate> c = set.candidates;
  std::sort(c.begin(), c.end(), [](const Candidate& x, const Candidate& y) {
    return std::tie(x.alpha_index, x.group, x.beta_index) < std::tie(y.alpha_index, y.group, y.beta_index);
  });
  c.erase(std::unique(c.begin(), c.end(),
                      [](const Candidate& x, const Candidate& y) {
                        return x.alpha_index == y.alpha_index && x.group == y.group && x.beta_index == y.beta_index;
                      }),
          c.end());
  auto minus_of = [&](const Candidate& x) -> int8_t {
    const Eigen::RowVector3d row = RowOf(f.M[x.group], t.ca[x.alpha_index], t.sa[x.alpha_index]);
    const double m = row(0) + row(1) * t.cb[x.beta_index] + row(2) * t.sb[x.beta_index];
    if (std::abs(m) < 1e-10) return ExactPlus(set.Q, set.grid, x.alpha_index, x.beta_index, x.group) ? 0 : 1;
    return m >= 0 ? 0 : 1;
  };
  size_t n = 0;
  for (int i = 0; i < r.na; ++i) {
    while (n < c.size() && c[n].alpha_index == i) {
      Run run{c[n].beta_index, c[n].beta_index + 1, int8_t(c[n].group), minus_of(c[n])};
      ++n;
      while (n < c.size() && c[n].alpha_index == i && c[n].group == run.group && c[n].beta_index == run.k1 &&
             minus_of(c[n]) == run.minus) {
        ++run.k1;
        ++n;
      }
      r.per_group[run.group] += run.k1 - run.k0;
      r.runs.push_back(run);
    }
    r.row_start[i + 1] = int64_t(r.runs.size());
  }
  return r;
}

bool HaveAvx2() {
  static const bool have = [] {
    __builtin_cpu_init();  // may run before libgcc's own initialisation
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }();
  return have;
}

namespace {

template <int NT>
__attribute__((target("avx2,fma"))) void AccumulateExcessAvx2(const double* cb, const double* sb, int n,
                                                              const double* r, const double* thr, double* out) {
  const __m256d sign = _mm256_set1_pd(-0.0), zero = _mm256_setzero_pd();
  __m256d r0[NT], r1[NT], r2[NT], th[NT];
  for (int t = 0; t < NT; ++t) {
    r0[t] = _mm256_set1_pd(r[3 * t]);
    r1[t] = _mm256_set1_pd(r[3 * t + 1]);
    r2[t] = _mm256_set1_pd(r[3 * t + 2]);
    th[t] = _mm256_set1_pd(thr[t]);
  }
  int k = 0;
  for (; k + 4 <= n; k += 4) {
    const __m256d c = _mm256_loadu_pd(cb + k), s = _mm256_loadu_pd(sb + k);
    __m256d acc = _mm256_loadu_pd(out + k);
    for (int t = 0; t < NT; ++t) {
      const __m256d v = _mm256_andnot_pd(sign, _mm256_fmadd_pd(r2[t], s, _mm256_fmadd_pd(r1[t], c, r0[t])));
      acc = _mm256_add_pd(acc, _mm256_max_pd(zero, _mm256_sub_pd(v, th[t])));
    }
    _mm256_storeu_pd(out + k, acc);
  }
  for (; k < n; ++k)
    for (int t = 0; t < NT; ++t)
      out[k] += std::max(0.0, std::abs(r[3 * t] + r[3 * t + 1] * cb[k] + r[3 * t + 2] * sb[k]) - thr[t]);
}

void AccumulateExcessScalar(int nt, const double* cb, const double* sb, int n, const double* r, const double* thr,
                            double* out) {
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < n; ++k)
      out[k] += std::max(0.0, std::abs(r[3 * t] + r[3 * t + 1] * cb[k] + r[3 * t + 2] * sb[k]) - thr[t]);
}

}  // namespace

void AccumulateExcess(int nt, const double* cb, const double* sb, int n, const double* r, const double* thr,
                      double* out) {
  if (!HaveAvx2()) return AccumulateExcessScalar(nt, cb, sb, n, r, thr, out);
  switch (nt) {
    case 4:
      return AccumulateExcessAvx2<4>(cb, sb, n, r, thr, out);
    case 3:
      return AccumulateExcessAvx2<3>(cb, sb, n, r, thr, out);
    case 2:
      return AccumulateExcessAvx2<2>(cb, sb, n, r, thr, out);
    default:
      return AccumulateExcessAvx2<1>(cb, sb, n, r, thr, out);
  }
}

}  // namespace standcal::estimator::internal
