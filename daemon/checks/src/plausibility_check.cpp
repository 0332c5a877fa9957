// Plausibility of one dwell (plausibility_check.hpp).
#include "standcal/checks/plausibility_check.hpp"

#include <fmt/format.h>
#include <cmath>
#include <cstdio>

namespace standcal::checks {

namespace {
std::string Fmt(double v) { return fmt::format("{:.4g}", v); }
}  // namespace

PlausibilityLimits MakePlausibilityLimits(const estimator::PlanOptions& plan, double g_model,
                                          const settings::CheckOptions& checks) {
  PlausibilityLimits l;
  l.g_model = g_model;
  l.Q = plan.Q;
  l.bounds = plan.bounds;
  l.envelope = plan.envelope;
  l.spread_min = checks.accel_spread_min;
  l.constant_max_fraction = checks.accel_constant_max_fraction;
  l.abs_max = checks.accel_abs_max;
  l.sigma = plan.sigma.value_or(kNaN);
  l.sigma_coverage = checks.sigma_coverage;
  return l;
}

std::vector<std::string> CheckPlausibility(const PositionSeries& series, const PositionCheckResult& check,
                                           const PlausibilityLimits& l) {
  std::vector<std::string> failures;
  for (int k = 0; k < kNumAccelerometers; ++k) {
    const std::vector<double>& v = series.accel[k];
    const std::string who = "accelerometer " + std::to_string(k + 1) + ": ";
    if (v.empty()) continue;  // the sample-count checks report it
    const double spread = check.accel[k].full.spread;
    if (!(spread > l.spread_min))
      failures.push_back(who + "spread " + Fmt(spread) + " is not above accel_spread_min " + Fmt(l.spread_min) +
                         ": a frozen or saturated channel (a real accelerometer always shows noise)");
    std::size_t run = 1, longest = 1;
    for (std::size_t i = 1; i < v.size(); ++i) {
      run = v[i] == v[i - 1] ? run + 1 : 1;
      longest = std::max(longest, run);
    }
    if (v.size() > 1 && double(longest) > l.constant_max_fraction * double(v.size()))
      failures.push_back(who + "the same value for " + std::to_string(longest) + " of " + std::to_string(v.size()) +
                         " samples in a row (more than accel_constant_max_fraction " + Fmt(l.constant_max_fraction) +
                         "): a frozen converter");
    const auto& kept = check.accel[k].cut.kept;
    if (std::isfinite(l.sigma) && l.sigma_coverage > 0 && kept.count > 1 && std::isfinite(kept.spread)) {
      const double standard_error = kept.spread / std::sqrt(double(kept.count)) / l.g_model;
      if (l.sigma_coverage * standard_error > l.sigma)
        failures.push_back(who + "the standard error of the mean, " + Fmt(standard_error) + " g_model, times " +
                           "checks.sigma_coverage " + Fmt(l.sigma_coverage) + " exceeds sigma " + Fmt(l.sigma) +
                           ": sigma must cover at least the white noise of each averaged reading (lengthen "
                           "run.dwell_s, or raise sigma)");
    }
    if (std::isfinite(l.abs_max)) {
      std::size_t at_limit = 0;
      for (double x : v) at_limit += std::abs(x) >= l.abs_max;
      if (at_limit > 0)
        failures.push_back(who + std::to_string(at_limit) + " sample(s) at the converter's limit (|value| >= " +
                           "accel_abs_max " + Fmt(l.abs_max) + "): saturated");
    }
  }

  // Means against the nominal input at the reached angles. With the true
  // input direction u = R(θ) n within D = |θ|max + Σ v_max of Q m (each small
  // rotation moves it by at most its angle), reading_p/ĝ = (1 + U_pp) u_p +
  // Σ_j Γ′_pj u_j + w_p lies within scale_max·(|M_p| + D) + D +
  // Σ_j misalignment_max·(|M_j| + D) + bias_max of M_p.
  const double alpha = check.alpha.mean * estimator::kDegToRad, beta = check.beta.mean * estimator::kDegToRad;
  if (!std::isfinite(alpha) || !std::isfinite(beta)) return failures;
  const Eigen::Vector3d M = l.Q * estimator::NominalForce(alpha, beta);
  const Eigen::Vector3d theta_max(l.bounds.u23, l.bounds.u13, l.bounds.u12);
  const double D = theta_max.norm() + l.bounds.v_max.sum();
  const auto& env = l.envelope;
  Eigen::Vector3d mean;
  for (int k = 0; k < kNumAccelerometers; ++k) mean(k) = check.accel[k].full.mean / l.g_model;
  if (!mean.allFinite()) return failures;
  for (int p = 0; p < kNumAccelerometers; ++p) {
    double allowed = env.scale_max * (std::abs(M(p)) + D) + D + env.bias_max;
    for (int j = 0; j < 3; ++j)
      if (j != p) allowed += env.misalignment_max * (std::abs(M(j)) + D);
    if (std::abs(mean(p) - M(p)) > allowed)
      failures.push_back("accelerometer " + std::to_string(p + 1) + ": mean " + Fmt(mean(p)) +
                         " g_model where the stand's angles and the a-priori bounds (bounds.*) allow " + Fmt(M(p)) +
                         " ± " + Fmt(allowed));
  }
  // |f̄|/ĝ = |(I + Γ′)u + w|: each row of Γ′ has the scale error and at most two misalignments.
  const double spread_norm = env.scale_max + 2 * env.misalignment_max;
  const double lo = 1 - spread_norm - std::sqrt(3.0) * env.bias_max,
               hi = 1 + spread_norm + std::sqrt(3.0) * env.bias_max;
  const double norm = mean.norm();
  if (norm < lo || norm > hi)
    failures.push_back("|specific force| " + Fmt(norm) + " g_model, outside [" + Fmt(lo) + ", " + Fmt(hi) +
                       "] that the a-priori bounds allow");
  return failures;
}

}  // namespace standcal::checks
