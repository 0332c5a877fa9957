#pragma once
// The separable form of the regressors and the admissible runs of a grid
// (internal; used by the fast solver and the joint plan's whole-grid exchange).
//
// Every entry of a regressor f̄_p(α, β) (MODEL.md §2–3) is a product of one of
// (1, cos α, sin α) and one of (1, cos β, sin β), so for a dual vector λ
//   f̄_p(α, β)ᵀλ = A(α)ᵀ C B(β),   A = (1, cα, sα), B = (1, cβ, sβ),
// with a 3×3 matrix C per (λ, group p, sign of M_p) — DotCoef. Along one α row
// that is r0 + r1 cos β + r2 sin β (RowOf): two fused multiply-adds per
// candidate in a pass over per-β tables. The admissible candidates are kept as
// runs of β indices per (α row, group) with a constant sign of M_p, so such a
// pass never needs the candidate list.
#include <array>
#include <cstdint>
#include <vector>

#include "standcal/estimator/admissible.hpp"
#include "standcal/estimator/model.hpp"

namespace standcal::estimator::internal {

// Coefficient matrix E(a, b): value = Σ E(a,b) A_a(α) B_b(β).
using Coef = Eigen::Matrix3d;

struct Factored {
  std::array<Coef, 3> M;                  // M_j = (Q m)_j
  std::array<std::array<Coef, 3>, 3> QH;  // (Q H)_pk
};

Factored Factor(const Eigen::Matrix3d& Q);

// C such that f̄_p(α,β)ᵀλ = A(α)ᵀ C B(β) where M_p has sign `minus` (0: ≥ 0, 1: < 0).
Coef DotCoef(const Factored& f, const Vector18& lambda, int p, int minus);

inline Eigen::RowVector3d RowOf(const Coef& c, double ca, double sa) {
  return c.row(0) + ca * c.row(1) + sa * c.row(2);
}

// Admissible runs: contiguous β indices of one α row and group, one sign of M_p.
struct Run {
  int32_t k0, k1;  // [k0, k1)
  int8_t group;
  int8_t minus;
};

struct Runs {
  int na = 0, nb = 0;
  std::vector<Run> runs;
  std::vector<int64_t> row_start;  // runs of row i: [row_start[i], row_start[i+1])
  std::array<long, 3> per_group{0, 0, 0};
  long total() const { return per_group[0] + per_group[1] + per_group[2]; }
};

struct Tables {
  std::vector<double> ca, sa, cb, sb;  // cos/sin of grid values (radians as BuildAdmissibleSet computes them)
};

Tables MakeTables(const Grid& grid);

// The exact sign choice of Regressors(): the ⁺ place when M_p >= 0.
bool ExactPlus(const Eigen::Matrix3d& Q, const Grid& grid, int i, int k, int p);

// Admissibility of the whole grid, streamed row by row. Where the factored
// margin is within 1e-10 of kMinSignMargin the exact SignMargin decides, so
// the candidate set is identical to BuildAdmissibleSet's.
Runs AdmissibleRuns(const Grid& grid, const Eigen::Matrix3d& Q, const SignBounds& bounds, const Factored& f,
                    const Tables& t);

// Runs of an explicit candidate list.
Runs RunsOfSet(const AdmissibleSet& set, const Factored& f, const Tables& t);

// Whether this CPU runs the AVX2/FMA kernels (else their scalar forms).
bool HaveAvx2();

// For up to 4 dual vectors t at once (nt of them; r: (r0, r1, r2) per t,
// one α row's RowOf, thr: a threshold per t), over n β entries:
//   out[k] += Σ_t max(0, |r0_t + r1_t cb[k] + r2_t sb[k]| − thr_t).
void AccumulateExcess(int nt, const double* cb, const double* sb, int n, const double* r, const double* thr,
                      double* out);

}  // namespace standcal::estimator::internal
