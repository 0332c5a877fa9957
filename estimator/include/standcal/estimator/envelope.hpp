#pragma once
// What the guarantee assumes about the block beyond the admissibility bounds
// of MODEL.md §4 (docs/estimator.md §The envelope): `bounds.scale_max`,
// `bounds.misalignment_max`, `bounds.bias_max`. They do not change the plan.
// The fine stage's remainder bound starts from them (with the admissibility
// bounds on the stand errors and the mounting angles), the per-position
// plausibility check uses them, and estimates outside them are refused.
#include <string>

#include "standcal/common/result.hpp"

namespace standcal::estimator {

struct EnvelopeBounds {
  double scale_max = 0.1;          // |U_pp±|: scale errors up to 10 %
  double misalignment_max = 0.05;  // |Γ21|, |Γ31|, |Γ32|, rad
  double bias_max = 0.1;           // |w_p|, fractions of ĝ
  [[nodiscard]] Status Validate() const;
};

}  // namespace standcal::estimator
