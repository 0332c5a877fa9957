#pragma once
// The independent reference model's block (reference_model.hpp) from the
// simulator's options — what the simulator was told, not what it computed —
// so tests can check the simulator's and the daemon's readings against it.
#include "reference_model.hpp"
#include "standcal/sim/options.hpp"

namespace standcal::reference {

// Simulated block `i` on the simulated stand (the diagonal of Γ is the ±
// scale factors; the off-diagonal part's diagonal is ignored by Reading).
inline Block FromSimOptions(const sim::SimOptions& o, size_t i) {
  const sim::BlockOptions& s = o.Block(i);
  Block b;
  b.kappa = o.stand.kappa;
  b.alpha_star = o.stand.alpha_star;
  b.epsilon = o.stand.epsilon;
  b.dalpha = o.stand.dalpha;
  b.dbeta = o.stand.dbeta;
  b.Q = s.Q;
  b.gamma_plus = s.gamma_plus;
  b.gamma_minus = s.gamma_minus;
  b.gamma_off = s.gamma_offdiag;
  for (int p = 0; p < 3; ++p) b.gamma_off(p, p) = 0;
  b.vartheta = s.vartheta;
  b.bias = s.bias;
  b.g = o.gravity.g;
  b.g_model = o.gravity.g_model;
  return b;
}

}  // namespace standcal::reference
