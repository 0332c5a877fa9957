#pragma once
// The guarantee with several blocks on one fixture, at the estimator's level
// (docs/estimator.md, "Several blocks"): a stand and its blocks drawn inside
// the bounds (reference_model.hpp's RandomFixture), every block's averaged
// readings at its plan's positions from the independent model plus an error
// within ±σ·ĝ, each block estimated on its own, the stand's errors combined
// (shared_stand.hpp). The truth is the reference model's, never the
// estimator's. Shared by bench_guarantee_blocks and the estimator's test.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "standcal/estimator/estimates.hpp"
#include "standcal/estimator/plan.hpp"
#include "standcal/estimator/shared_stand.hpp"
#include "support/reference_model.hpp"

namespace standcal::testing {

struct FixtureOutcome {
  int blocks = 0;
  int trustworthy = 0;                     // blocks whose estimation can be trusted (Trustworthy())
  int silent_wrong = 0;                    // trusted blocks with an estimate or interval missing the truth
  std::vector<std::string> refusals;       // why the others were not trusted
  std::vector<std::string> wrong;          // what missed, one line each
  std::vector<double> ratios;              // |error| / guaranteed error of every trusted estimate
  int stand_combined = 0;                  // stand errors combined from ≥ 2 trusted blocks
  int stand_wrong = 0;                     // combined (or contradictory) where the truth is outside
  std::vector<double> stand_width_ratios;  // combined half-width / narrowest block's (≤ 1)
};

// `plans[b]`: block b's plan (its mounting), with σ. The readings' error is
// within ±0.98 σ·ĝ per accelerometer: at a random corner for half of the
// positions, uniform otherwise.
inline FixtureOutcome RunFixture(const std::vector<reference::Block>& blocks,
                                 const std::vector<const estimator::Plan*>& plans, double sigma, std::mt19937_64& rng) {
  FixtureOutcome out;
  out.blocks = int(blocks.size());
  std::uniform_real_distribution<double> u(-0.98, 0.98);
  std::vector<estimator::EstimationResult> trusted;
  std::vector<std::string> serials;
  const double d2r = 3.14159265358979323846 / 180;
  for (size_t b = 0; b < blocks.size(); ++b) {
    const reference::Block& block = blocks[b];
    const estimator::Plan& plan = *plans[b];
    std::vector<estimator::PositionMeasurement> measured;
    for (size_t i = 0; i < plan.positions.size(); ++i) {
      estimator::PositionMeasurement m;
      m.plan_index = int(i);
      m.alpha_deg = plan.positions[i].alpha_deg;
      m.beta_deg = plan.positions[i].beta_deg;
      Eigen::Vector3d reading = reference::Reading(block, m.alpha_deg * d2r, m.beta_deg * d2r);
      const bool corner = rng() % 2 == 0;
      for (int p = 0; p < 3; ++p) {
        const double e = corner ? (rng() % 2 ? 0.98 : -0.98) : u(rng);
        reading(p) += e * sigma * block.g_model;
      }
      m.mean_reading = reading;
      measured.push_back(m);
    }
    estimator::EstimationOptions options;
    options.g_model = block.g_model;
    options.sigma = sigma;
    const estimator::EstimationResult r = estimator::EstimateFromMeasurements(plan, measured, options);
    const std::string serial = fmt::format("B{}", b + 1);
    if (!r.Trustworthy()) {
      out.refusals.push_back(serial + ": " + r.Problem());
      continue;
    }
    ++out.trustworthy;
    const Eigen::Matrix<double, 18, 1> truth = reference::Targets(block);
    bool wrong = false;
    for (size_t k = 0; k < r.parameters.size() && k < 18; ++k) {
      const auto& p = r.parameters[k];
      const double err = std::abs(p.estimate - truth(int(k)));
      if (!p.guaranteed_error || err > *p.guaranteed_error * (1 + 1e-9) + 1e-15) {
        wrong = true;
        out.wrong.push_back(fmt::format("{} {}: |{:.9g} − {:.9g}| > {}", serial, p.name, p.estimate, truth(int(k)),
                                        p.guaranteed_error ? fmt::format("{:.3g}", *p.guaranteed_error) : "none"));
      } else {
        out.ratios.push_back(err / *p.guaranteed_error);
      }
      if (p.a_posteriori &&
          std::abs(p.a_posteriori->estimate - truth(int(k))) > p.a_posteriori->half_width * (1 + 1e-9) + 1e-15) {
        wrong = true;
        out.wrong.push_back(fmt::format("{} {}: a-posteriori {:.9g} ± {:.3g} misses {:.9g}", serial, p.name,
                                        p.a_posteriori->estimate, p.a_posteriori->half_width, truth(int(k))));
      }
    }
    if (wrong) ++out.silent_wrong;
    trusted.push_back(r);
    serials.push_back(serial);
  }
  if (trusted.size() >= 2) {
    const Eigen::Matrix<double, 18, 1> truth = reference::Targets(blocks.front());
    for (const auto& s : estimator::CombineStandErrors(serials, trusted)) {
      ++out.stand_combined;
      const int k = s.name == "kappa" ? 0 : s.name == "epsilon" ? 2 : 1;
      if (!s.consistent || std::abs(s.estimate - truth(k)) > s.error * (1 + 1e-9) + 1e-15) {
        ++out.stand_wrong;
        out.wrong.push_back(fmt::format(
            "stand {}: {}", s.name,
            s.consistent ? fmt::format("{:.9g} ± {:.3g} misses {:.9g}", s.estimate, s.error, truth(k)) : s.problem));
      } else if (s.narrowest_error > 0) {
        out.stand_width_ratios.push_back(s.error / s.narrowest_error);
      }
    }
  }
  return out;
}

// The mountings the fixtures cycle through: the identity, an axis
// permutation, a general rotation (30°, 20°, 45°), 180° about x, and 90°
// about z.
inline std::vector<Eigen::Matrix3d> FixtureMountings() {
  const double d = 3.14159265358979323846 / 180;
  Eigen::Matrix3d perm;
  perm << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  return {Eigen::Matrix3d::Identity(), perm, estimator::MountingFromAngles(30 * d, 20 * d, 45 * d),
          estimator::MountingFromAngles(180 * d, 0, 0), estimator::MountingFromAngles(0, 0, 90 * d)};
}

// The plan of each of FixtureMountings() on `base`'s grid, bounds and σ.
inline std::vector<estimator::Plan> FixturePlans(const estimator::PlanOptions& base) {
  std::vector<estimator::Plan> plans;
  for (const auto& Q : FixtureMountings()) {
    estimator::PlanOptions o = base;
    o.Q = Q;
    plans.push_back(estimator::ComputePlan(o));
  }
  return plans;
}

// Fixture number `run` of a sequence: 2 + run % 3 blocks, their mountings
// FixtureMountings() from index `run` on (so consecutive blocks differ).
inline FixtureOutcome RunNthFixture(int run, const std::vector<estimator::Plan>& plans, double sigma,
                                    const reference::Draw& draw, std::mt19937_64& rng) {
  const std::vector<Eigen::Matrix3d> mountings = FixtureMountings();
  const int n = 2 + run % 3;
  std::vector<Eigen::Matrix3d> q;
  std::vector<const estimator::Plan*> p;
  for (int b = 0; b < n; ++b) {
    const size_t m = size_t(run + b) % mountings.size();
    q.push_back(mountings[m]);
    p.push_back(&plans[m]);
  }
  return RunFixture(reference::RandomFixture(rng, draw, q), p, sigma, rng);
}

}  // namespace standcal::testing
