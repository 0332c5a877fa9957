// The shortest dwell meeting an accuracy: see accuracy_dwell.hpp.
#include "standcal/planning/accuracy_dwell.hpp"

#include <algorithm>
#include <cmath>

#include "standcal/estimator/predicted_errors.hpp"

namespace standcal::planning {

namespace {

// The scan's step: a dwell found between two scanned ones is bisected to the
// sample, so the step only has to be fine enough not to step over a dwell
// range that meets between two that miss (σ_A measured is not monotone).
constexpr double kScanStep = 1.01;

bool ErrorsMeet(const std::vector<estimator::PredictedError>& errors,
                const std::vector<AccuracyRequirement>& requirements) {
  for (const AccuracyRequirement& r : requirements) {
    auto it = std::find_if(errors.begin(), errors.end(), [&](const auto& e) { return e.name == r.name; });
    if (it == errors.end() || !(it->total <= r.required)) return false;
  }
  return true;
}

}  // namespace

AccuracyCandidate MakeAccuracyCandidate(const estimator::Plan& plan, double tolerance,
                                        const estimator::MotionOptions& motion, double dwell_s,
                                        const SigmaOfDwell& sigma_of, double characterisation_s) {
  estimator::MotionOptions m = motion;
  m.dwell_s = dwell_s;
  const estimator::RunTime rt = estimator::WithPerPositionTimes(*plan.run_time, m);
  AccuracyCandidate c;
  c.tolerance = tolerance;
  c.dwell_s = dwell_s;
  c.sigma = sigma_of(dwell_s, rt.total_s);
  c.positions = int(plan.positions.size());
  c.characterisation_s = characterisation_s;
  c.bench_time_s = rt.total_s + characterisation_s;
  if (std::isfinite(c.sigma))
    for (const auto& e : estimator::PredictGuaranteedErrors(plan, c.sigma))
      c.targets.push_back({e.name, e.sum_abs_w, e.remainder, e.total});
  return c;
}

bool MeetsRequirements(const AccuracyCandidate& c, const std::vector<AccuracyRequirement>& requirements) {
  if (!std::isfinite(c.sigma) || !(c.sigma > 0)) return false;
  for (const AccuracyRequirement& r : requirements) {
    auto it = std::find_if(c.targets.begin(), c.targets.end(), [&](const auto& t) { return t.name == r.name; });
    if (it == c.targets.end() || !(it->total <= r.required)) return false;
  }
  return true;
}

double LargestFeasibleSigma(const estimator::Plan& plan, const std::vector<AccuracyRequirement>& requirements) {
  // Above required / Σ|w| the noise part alone misses; σ is a fraction of ĝ.
  double hi = 1.0;
  const std::vector<estimator::PredictedError> unit = estimator::PredictGuaranteedErrors(plan, 1.0);
  for (const AccuracyRequirement& r : requirements) {
    auto it = std::find_if(unit.begin(), unit.end(), [&](const auto& e) { return e.name == r.name; });
    if (it == unit.end()) return 0;
    if (it->sum_abs_w > 0) hi = std::min(hi, r.required / it->sum_abs_w);
  }
  auto meets = [&](double s) { return ErrorsMeet(estimator::PredictGuaranteedErrors(plan, s), requirements); };
  if (meets(hi)) return hi;
  double lo = hi * 1e-9;
  if (!meets(lo)) return 0;
  // Bisection in log σ first (the range spans decades), then linear.
  while (hi / lo > 1.01) {
    const double mid = std::sqrt(lo * hi);
    (meets(mid) ? lo : hi) = mid;
  }
  while (hi - lo > 1e-9 * hi) {
    const double mid = 0.5 * (lo + hi);
    (meets(mid) ? lo : hi) = mid;
  }
  return lo;
}

std::optional<AccuracyCandidate> ShortestDwellCandidate(const estimator::Plan& plan, double tolerance,
                                                        const estimator::MotionOptions& motion,
                                                        const std::vector<AccuracyRequirement>& requirements,
                                                        const DwellRange& range, const SigmaOfDwell& sigma_of,
                                                        double characterisation_s) {
  if (!plan.run_time || requirements.empty()) return std::nullopt;
  const double sigma_max = LargestFeasibleSigma(plan, requirements);
  if (!(sigma_max > 0)) return std::nullopt;
  const bool samples = range.rate_hz > 0;
  // Dwells as whole samples (m / rate) within [min_s, max_s].
  const double lo = samples ? std::ceil(range.min_s * range.rate_hz - 1e-9) / range.rate_hz : range.min_s;
  const double hi = samples ? std::floor(range.max_s * range.rate_hz + 1e-9) / range.rate_hz : range.max_s;
  if (!(lo > 0) || lo > hi) return std::nullopt;
  auto snap = [&](double t) { return samples ? std::round(t * range.rate_hz) / range.rate_hz : t; };
  std::vector<double> grid;
  for (double t = lo; t < hi; t *= kScanStep) grid.push_back(std::min(hi, std::max(lo, snap(t))));
  grid.push_back(hi);
  for (double t : range.also)
    if (t >= lo && t <= hi) grid.push_back(t);
  std::sort(grid.begin(), grid.end());
  grid.erase(std::unique(grid.begin(), grid.end()), grid.end());

  estimator::MotionOptions m = motion;
  auto sigma_at = [&](double t) {
    m.dwell_s = t;
    return sigma_of(t, estimator::WithPerPositionTimes(*plan.run_time, m).total_s);
  };
  auto below = [&](double t) {
    const double s = sigma_at(t);
    return std::isfinite(s) && s > 0 && s <= sigma_max;
  };
  size_t g = 0;
  while (g < grid.size() && !below(grid[g])) ++g;
  // The first scanned dwell whose predicted errors meet (σ ≤ sigma_max, then
  // re-checked on the candidate itself: the guarantee is the candidate's).
  for (; g < grid.size(); ++g) {
    if (!below(grid[g])) continue;
    double t = grid[g];
    if (g > 0) {
      double a = grid[g - 1];  // misses
      if (samples) {
        long ma = std::lround(a * range.rate_hz), mb = std::lround(t * range.rate_hz);
        while (mb - ma > 1) {
          const long mid = ma + (mb - ma) / 2;
          (below(double(mid) / range.rate_hz) ? mb : ma) = mid;
        }
        t = double(mb) / range.rate_hz;
      } else {
        for (int i = 0; i < 60 && t - a > 1e-9 * t; ++i) {
          const double mid = 0.5 * (a + t);
          (below(mid) ? t : a) = mid;
        }
      }
    }
    AccuracyCandidate c = MakeAccuracyCandidate(plan, tolerance, motion, t, sigma_of, characterisation_s);
    if (!MeetsRequirements(c, requirements) && t != grid[g])
      c = MakeAccuracyCandidate(plan, tolerance, motion, grid[g], sigma_of, characterisation_s);
    if (!MeetsRequirements(c, requirements)) continue;
    // σ_max is met to a relative 1e-9: a sample or two shorter may still meet
    // when checked on the candidate itself.
    for (int step = 0; samples && step < 3; ++step) {
      const double shorter = double(std::lround(c.dwell_s * range.rate_hz) - 1) / range.rate_hz;
      if (shorter < lo * (1 - 1e-12)) break;
      AccuracyCandidate d = MakeAccuracyCandidate(plan, tolerance, motion, shorter, sigma_of, characterisation_s);
      if (!MeetsRequirements(d, requirements)) break;
      c = std::move(d);
    }
    c.shortest_dwell = true;
    return c;
  }
  return std::nullopt;
}

}  // namespace standcal::planning
