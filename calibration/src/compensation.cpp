#include "standcal/calibration/compensation.hpp"

#include <cmath>
#include <limits>

namespace standcal::calibration {

Eigen::Vector3d ReadingFromCounts(const Calibration& c, const Eigen::Vector3d& counts) {
  return counts * c.metadata.counts_scale;
}

Eigen::Vector3d Compensate(const Calibration& c, const Eigen::Vector3d& reading) {
  const Eigen::Vector3d x = reading - c.bias;
  return c.compensation[SignPatternOf(x)] * x;
}

Eigen::MatrixX3d CompensateBatch(const Calibration& c, const Eigen::MatrixX3d& readings) {
  Eigen::MatrixX3d out(readings.rows(), 3);
  for (Eigen::Index i = 0; i < readings.rows(); ++i)
    out.row(i) = Compensate(c, readings.row(i).transpose()).transpose();
  return out;
}

CompensatedSample CompensateWithBound(const Calibration& c, const Eigen::Vector3d& reading) {
  CompensatedSample out;
  const Eigen::Vector3d x = reading - c.bias;
  out.signs = SignPatternOf(x);
  const Eigen::Matrix3d& C = c.compensation[out.signs];
  out.force = C * x;
  const Eigen::Matrix3d absC = C.cwiseAbs();
  const Eigen::Vector3d absf = out.force.cwiseAbs();
  Eigen::Matrix3d E = c.block.MatrixError(out.signs);
  const double inf = std::numeric_limits<double>::infinity();
  for (int round = 0; round <= 3; ++round) {
    const Eigen::Matrix3d A = absC * E;
    // The Neumann series Σ Aᵏ converges iff the spectral radius of A is < 1;
    // the max row sum bounds it (A ≥ 0), and is what we require.
    if (!(A.rowwise().sum().maxCoeff() < 1)) {
      out.bound.setConstant(inf);
      return out;
    }
    const Eigen::Vector3d rhs = absC * (E * absf + c.bias_error);
    out.bound = (Eigen::Matrix3d::Identity() - A).inverse() * rhs;
    // Axes whose sign is not certain: widen E_pp to cover the other scale factor.
    int uncertain = 0;
    for (int p = 0; p < 3; ++p) {
      const double signed_f = (out.signs & (1 << p)) ? -out.force(p) : out.force(p);
      if (signed_f <= out.bound(p)) uncertain |= 1 << p;
    }
    if (uncertain == out.uncertain_sign_axes) break;
    out.uncertain_sign_axes = uncertain;
    E = c.block.MatrixError(out.signs);
    for (int p = 0; p < 3; ++p) {
      if (!(uncertain & (1 << p))) continue;
      const bool minus = out.signs & (1 << p);
      const double used = minus ? c.block.scale_minus(p) : c.block.scale_plus(p);
      const double other = minus ? c.block.scale_plus(p) : c.block.scale_minus(p);
      const double other_error = minus ? c.block.scale_plus_error(p) : c.block.scale_minus_error(p);
      E(p, p) = std::max(E(p, p), std::abs(used - other) + other_error);
    }
  }
  return out;
}

}  // namespace standcal::calibration
