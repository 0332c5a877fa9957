// A-posteriori intervals (aposteriori_bounds.hpp): 36 LPs over one Clp model.
// Variables are the deviations d = (t − t0)/σ, so every number Clp sees is of
// order one.
#include <ClpSimplex.hpp>
#include <CoinPackedMatrix.hpp>

#include <algorithm>
#include <cmath>

#include "standcal/estimator/aposteriori_bounds.hpp"

namespace standcal::estimator {

namespace {

// min c·d over l ≤ J d ≤ u, lb ≤ d ≤ ub, certified: for any multipliers y,
//   c·d = yᵀJd + (c − Jᵀy)·d ≥ Σ_i min(y_i l_i, y_i u_i) + Σ_j min(g_j lb_j, g_j ub_j).
// The LP's own row duals give a bound that is tight at its optimum; any
// inexactness makes it lower, never higher than the true minimum.
struct CertifiedMin {
  bool ok = false;
  double value = 0;
};

CertifiedMin SolveMin(ClpSimplex& model, const Eigen::MatrixXd& J, const std::vector<double>& l,
                      const std::vector<double>& u, const std::vector<double>& lb, const std::vector<double>& ub,
                      const Vector18& c) {
  CertifiedMin out;
  for (int j = 0; j < kNumParameters; ++j) model.setObjectiveCoefficient(j, c(j));
  model.primal();
  if (model.status() != 0) return out;
  const double* dual = model.dualRowSolution();
  const int n = int(J.rows());
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) y(i) = dual[i];
  const Vector18 g = c - J.transpose() * y;
  double bound = 0;
  for (int i = 0; i < n; ++i) bound += std::min(y(i) * l[i], y(i) * u[i]);
  for (int j = 0; j < kNumParameters; ++j) bound += std::min(g(j) * lb[j], g(j) * ub[j]);
  out.ok = std::isfinite(bound);
  out.value = bound;
  return out;
}

}  // namespace

AposterioriBox ComputeAposterioriBox(const LinearizedData& data, double sigma, const Vector18& box) {
  AposterioriBox out;
  const int n = int(data.rows.size());
  if (n == 0 || !(sigma > 0) || !box.allFinite()) {
    out.message = "no measurements, no sigma or no a-priori box";
    return out;
  }
  CoinPackedMatrix matrix(false, 0, 0);
  matrix.setDimensions(0, kNumParameters);
  std::vector<double> l(n), u(n);
  Eigen::MatrixXd J(n, kNumParameters);
  std::vector<int> idx;
  std::vector<double> val;
  for (int i = 0; i < n; ++i) {
    const LinearizedRow& row = data.rows[i];
    idx.clear();
    val.clear();
    for (int j = 0; j < kNumParameters; ++j)
      if (row.jacobian(j) != 0) {
        idx.push_back(j);
        val.push_back(row.jacobian(j));
      }
    matrix.appendRow(int(idx.size()), idx.data(), val.data());
    J.row(i) = row.jacobian.transpose();
    const double allowed = 1.0 + row.remainder / sigma;
    l[i] = row.residual / sigma - allowed;
    u[i] = row.residual / sigma + allowed;
  }
  std::vector<double> lb(kNumParameters), ub(kNumParameters), cost(kNumParameters, 0.0);
  for (int j = 0; j < kNumParameters; ++j) {
    ub[j] = std::abs(box(j)) / sigma;
    lb[j] = -ub[j];
  }
  ClpSimplex model;
  model.setLogLevel(0);
  model.loadProblem(matrix, lb.data(), ub.data(), cost.data(), l.data(), u.data());
  model.dual();  // a feasible start (or the proof that there is none)
  if (model.status() == 1) {
    out.message = "no parameter vector within the a-priori box fits every measurement within sigma";
    return out;
  }
  if (model.status() != 0) {
    out.message = "Clp stopped with status " + std::to_string(model.status()) + " on the a-posteriori LPs";
    return out;
  }
  for (int k = 0; k < kNumParameters; ++k) {
    Vector18 c = Vector18::Zero();
    c(k) = 1.0;
    const CertifiedMin lo = SolveMin(model, J, l, u, lb, ub, c);
    const CertifiedMin hi = SolveMin(model, J, l, u, lb, ub, -c);
    if (!lo.ok || !hi.ok) {
      out.message = "Clp failed on the a-posteriori interval of target " + std::to_string(k + 1);
      return out;
    }
    // Never outside the a-priori box (the LP's own bounds), never inverted.
    const double low = std::max(lo.value, lb[k]);
    const double high = std::min(-hi.value, ub[k]);
    out.lower(k) = data.t0(k) + sigma * std::min(low, high);
    out.upper(k) = data.t0(k) + sigma * std::max(low, high);
  }
  out.feasible = true;
  return out;
}

}  // namespace standcal::estimator
