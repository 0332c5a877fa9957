#include "standcal/estimator/admissible.hpp"

#include <cmath>
#include <sstream>

namespace standcal::estimator {

int GridAxis::Count() const {
  if (!(step_deg > 0) || stop_deg < start_deg) return 0;
  return int(std::floor((stop_deg - start_deg) / step_deg + 1e-9)) + 1;
}

Status GridAxis::Validate(const std::string& name) const {
  std::ostringstream s;
  if (!(step_deg > 0))
    s << name << ": step must be > 0 degrees, got " << step_deg;
  else if (stop_deg < start_deg)
    s << name << ": stop (" << stop_deg << ") must be >= start (" << start_deg << ")";
  else if (start_deg < -360 || stop_deg > 720)
    s << name << ": range must lie within [-360, 720] degrees";
  else if (Count() > 100000)
    s << name << ": more than 100000 grid values (step too small for the range)";
  if (s.str().empty()) return OkStatus();
  return InvalidArgument(s.str());
}

Status Grid::Validate() const {
  if (Status s = alpha.Validate("grid.alpha"); !s) return s;
  return beta.Validate("grid.beta");
}

double SignBounds::u_max(int p, int j) const {
  if (p > j) std::swap(p, j);
  if (p == 0 && j == 1) return u12;
  if (p == 0 && j == 2) return u13;
  if (p == 1 && j == 2) return u23;
  return 0.0;
}

Status SignBounds::Validate() const {
  for (int k = 0; k < 3; ++k)
    if (!(v_max(k) >= 0) || v_max(k) > 0.5) return InvalidArgument("bounds.v_max: each entry must be in [0, 0.5] rad");
  for (double u : {u12, u13, u23})
    if (!(u >= 0) || u > 0.5) return InvalidArgument("bounds.u_max: each entry must be in [0, 0.5] rad");
  return OkStatus();
}

double SignMargin(const Eigen::Matrix3d& Q, const SignBounds& bounds, double alpha, double beta, int p) {
  const Eigen::Vector3d M = Q * NominalForce(alpha, beta);
  const Eigen::Matrix3d QH = Q * StandErrorMatrix(alpha, beta);
  double s = 0.0;
  for (int k = 0; k < 3; ++k) s += std::abs(QH(p, k)) * bounds.v_max(k);
  for (int j = 0; j < 3; ++j)
    if (j != p) s += std::abs(M(j)) * bounds.u_max(p, j);
  return std::abs(M(p)) - s;
}

Vector18 AdmissibleSet::RegressorOf(const Candidate& c) const {
  return Regressor(Q, AlphaDeg(c) * kDegToRad, BetaDeg(c) * kDegToRad, c.group);
}

AdmissibleSet BuildAdmissibleSet(const Grid& grid, const Eigen::Matrix3d& Q, const SignBounds& bounds) {
  AdmissibleSet set;
  set.grid = grid;
  set.Q = Q;
  set.bounds = bounds;
  const int na = grid.alpha.Count(), nb = grid.beta.Count();
  set.candidates.reserve(size_t(na) * nb * 3);
  for (int i = 0; i < na; ++i) {
    const double a = grid.alpha.Value(i);
    for (int k = 0; k < nb; ++k) {
      const double b = grid.beta.Value(k);
      for (int p = 0; p < 3; ++p) {
        // Strict inequality: a point on the boundary has a sign that the
        // bounds cannot guarantee (MODEL.md §4).
        if (SignMargin(Q, bounds, a * kDegToRad, b * kDegToRad, p) > kMinSignMargin) {
          set.candidates.push_back({i, k, p});
          ++set.per_group[p];
        }
      }
    }
  }
  set.candidates.shrink_to_fit();
  return set;
}

}  // namespace standcal::estimator
