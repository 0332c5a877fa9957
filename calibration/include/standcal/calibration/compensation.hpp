#pragma once
// Applying a calibration to raw readings: f = C_s (r − b), s = the signs of
// r − b (calibration.hpp, docs/calibration.md §2), one sample or a batch, and
// the bound on the error of f that the guaranteed errors imply.
#include <Eigen/Dense>

#include "standcal/calibration/calibration.hpp"

namespace standcal::calibration {

// Readings in the calibration's reading unit from raw block counts
// (r = counts × counts_scale).
Eigen::Vector3d ReadingFromCounts(const Calibration& c, const Eigen::Vector3d& counts);

// The specific force in the block's frame, in the reading unit, gravity ≈ ĝ.
Eigen::Vector3d Compensate(const Calibration& c, const Eigen::Vector3d& reading);

// One reading per row (N×3) → one force per row.
Eigen::MatrixX3d CompensateBatch(const Calibration& c, const Eigen::MatrixX3d& readings);

struct CompensatedSample {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  // Per axis, a bound on |force − true force| that holds whenever every block
  // parameter is within its guaranteed error of its estimate and the readings
  // follow the block's model exactly (reading noise is not included: add
  // |C_s|·noise for noisy readings). +inf when the errors are too large for
  // the bound to close (spectral radius of |C_s|·E ≥ 1).
  Eigen::Vector3d bound = Eigen::Vector3d::Zero();
  SignPattern signs = 0;  // the pattern used (from r − b)
  // Axes whose input sign is not certain within the bound: there the bound
  // also covers the other sign's scale factor.
  int uncertain_sign_axes = 0;  // bit p
};

// The bound, derived in docs/calibration.md §3: with E the element-wise bounds
// on the model matrix and e_b those on b, the error r of f satisfies
// |r| ≤ |C_s| (E (|f| + |r|) + e_b), so |r| ≤ (I − |C_s|E)⁻¹ |C_s| (E|f| + e_b)
// (a Neumann series of non-negative matrices). Where s_p f_p ≤ r_p the true
// input of axis p may have the other sign, and E_pp is widened to cover the
// other scale factor too; this is repeated until no further axis is affected.
CompensatedSample CompensateWithBound(const Calibration& c, const Eigen::Vector3d& reading);

}  // namespace standcal::calibration
