#pragma once
#include <string>

#include "standcal/estimator/plan.hpp"

namespace standcal::report {

// An SVG with one panel per accelerometer group: admissible grid points shaded,
// the plan's positions that use the group marked, and every other plan
// position drawn hollow (all three accelerometers are read there).
std::string AdmissibleFigureSvg(const estimator::AdmissibleSet& set, const estimator::Plan& plan);

}  // namespace standcal::report
