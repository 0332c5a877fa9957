#pragma once
// The measurements of a run, linearised at one point t0 of the targets'
// space (measurement_model.hpp): for every usable measurement i,
//
//   z_i = h_i(t0) + J_i (t − t0) + R_i(t) + ρ_i,   |R_i(t)| ≤ remainder_i on the box,
//                                                  |ρ_i| ≤ σ (the run's assumption).
//
// Two linear programmes read this (consistency_test.hpp, aposteriori_bounds.hpp):
// the smallest σ any parameter vector fits, and the range of each target over
// the parameter vectors that fit within σ.
#include <vector>

#include "standcal/estimator/model.hpp"

namespace standcal::estimator {

struct LinearizedRow {
  int position = -1;                     // plan position index
  int group = 0;                         // 0-based accelerometer
  double residual = 0;                   // z_i − h_i(t0)
  Vector18 jacobian = Vector18::Zero();  // ∂h_i/∂t at t0
  double remainder = 0;                  // bound on |R_i| over the box
};

struct LinearizedData {
  Vector18 t0 = Vector18::Zero();
  std::vector<LinearizedRow> rows;
};

}  // namespace standcal::estimator
