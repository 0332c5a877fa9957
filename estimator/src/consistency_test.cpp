// The Chebyshev consistency LP (consistency_test.hpp), with Clp.
//
//   minimise s   subject to   J_i d + s ≥ r_i,   −J_i d + s ≥ −r_i   (every row i)
//
// in units of `scale` (d and s divided by it), so that Clp's absolute
// tolerances (1e-7) are relative to σ rather than to 1.
#include <ClpSimplex.hpp>
#include <CoinPackedMatrix.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "standcal/estimator/consistency_test.hpp"

namespace standcal::estimator {

ChebyshevFit FitChebyshev(const LinearizedData& data, double scale) {
  ChebyshevFit fit;
  const int n = int(data.rows.size());
  if (n == 0 || !(scale > 0)) {
    fit.message = "no measurements to test";
    return fit;
  }
  const int ncols = kNumParameters + 1;  // d (18, free), s ≥ 0
  CoinPackedMatrix matrix(false, 0, 0);
  matrix.setDimensions(0, ncols);
  std::vector<double> row_lower, row_upper;
  std::vector<int> idx;
  std::vector<double> val;
  for (const LinearizedRow& row : data.rows) {
    for (double sign : {1.0, -1.0}) {
      idx.clear();
      val.clear();
      for (int j = 0; j < kNumParameters; ++j)
        if (row.jacobian(j) != 0) {
          idx.push_back(j);
          val.push_back(sign * row.jacobian(j));
        }
      idx.push_back(kNumParameters);
      val.push_back(1.0);
      matrix.appendRow(int(idx.size()), idx.data(), val.data());
      row_lower.push_back(sign * row.residual / scale);
      row_upper.push_back(COIN_DBL_MAX);
    }
  }
  std::vector<double> col_lower(ncols, -COIN_DBL_MAX), col_upper(ncols, COIN_DBL_MAX), cost(ncols, 0.0);
  col_lower[kNumParameters] = 0.0;
  cost[kNumParameters] = 1.0;
  ClpSimplex model;
  model.setLogLevel(0);
  model.loadProblem(matrix, col_lower.data(), col_upper.data(), cost.data(), row_lower.data(), row_upper.data());
  model.dual();
  if (model.status() != 0) {
    fit.message = "Clp stopped with status " + std::to_string(model.status()) + " on the Chebyshev fit";
    return fit;
  }
  const double* x = model.primalColumnSolution();
  Vector18 d;
  for (int j = 0; j < kNumParameters; ++j) d(j) = x[j];

  // The witness, evaluated exactly: its largest residual is an upper bound.
  std::vector<double> residual(n);
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    residual[i] = std::abs(data.rows[i].residual / scale - data.rows[i].jacobian.dot(d));
    worst = std::max(worst, residual[i]);
  }
  fit.sigma_min = worst * scale;
  fit.witness = data.t0 + scale * d;

  // The dual, projected onto {y : Jᵀy = 0}: |yᵀr| / ‖y‖₁ is a lower bound.
  const double* dual = model.dualRowSolution();
  Eigen::VectorXd y(n), r(n);
  Eigen::MatrixXd J(n, kNumParameters);
  for (int i = 0; i < n; ++i) {
    y(i) = dual[2 * i] - dual[2 * i + 1];
    r(i) = data.rows[i].residual / scale;
    J.row(i) = data.rows[i].jacobian.transpose();
  }
  const Eigen::VectorXd correction = J * (J.transpose() * J).completeOrthogonalDecomposition().solve(J.transpose() * y);
  y -= correction;
  const double l1 = y.lpNorm<1>();
  fit.sigma_min_lower = l1 > 0 ? std::min(fit.sigma_min, std::abs(y.dot(r)) / l1 * scale) : 0.0;

  // Active rows: those at the maximum (to a relative 1e-6 of it).
  for (int i = 0; i < n; ++i)
    if (residual[i] >= worst * (1 - 1e-6)) fit.active_rows.push_back(i);
  std::sort(fit.active_rows.begin(), fit.active_rows.end(), [&](int a, int b) { return residual[a] > residual[b]; });
  fit.solved = true;
  return fit;
}

}  // namespace standcal::estimator
