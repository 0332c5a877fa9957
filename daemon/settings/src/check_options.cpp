#include "standcal/settings/check_options.hpp"

#include <cmath>

#include "standcal/config/section.hpp"

namespace standcal::settings {

Status CheckOptions::Validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (!positive(angle_spread_max_deg)) return InvalidArgument("checks.angle_spread_max_deg must be > 0");
  if (!positive(angle_trend_max_deg_s)) return InvalidArgument("checks.angle_trend_max_deg_s must be > 0");
  if (!positive(accel_spread_max)) return InvalidArgument("checks.accel_spread_max must be > 0");
  if (!positive(accel_trend_max)) return InvalidArgument("checks.accel_trend_max must be > 0");
  if (!positive(accel_mean_stability_max)) return InvalidArgument("checks.accel_mean_stability_max must be > 0");
  if (min_samples < 3) return InvalidArgument("checks.min_samples must be >= 3 (a trend needs 3 points)");
  if (min_angle_samples < 1) return InvalidArgument("checks.min_angle_samples must be >= 1");
  if (!(transient_max_fraction >= 0 && transient_max_fraction < 1))
    return InvalidArgument("checks.transient_max_fraction must be in [0, 1)");
  if (!(transient_step_fraction > 0 && transient_step_fraction <= 1))
    return InvalidArgument("checks.transient_step_fraction must be in (0, 1]");
  if (!(trend_significance_sigma >= 0 && std::isfinite(trend_significance_sigma)))
    return InvalidArgument("checks.trend_significance_sigma must be >= 0");
  if (!(accel_spread_min >= 0 && accel_spread_min < accel_spread_max))
    return InvalidArgument("checks.accel_spread_min must be >= 0 and below checks.accel_spread_max");
  if (!(accel_constant_max_fraction > 0 && accel_constant_max_fraction <= 1))
    return InvalidArgument("checks.accel_constant_max_fraction must be in (0, 1]");
  if (!std::isnan(accel_abs_max) && !(accel_abs_max > 0)) return InvalidArgument("checks.accel_abs_max must be > 0");
  if (!(max_missing_fraction >= 0 && max_missing_fraction <= 0.5))
    return InvalidArgument("checks.max_missing_fraction must be in [0, 0.5]");
  if (max_gap_samples < 0) return InvalidArgument("checks.max_gap_samples must be >= 0");
  return OkStatus();
}

CheckOptions CheckOptions::FromYaml(const config::Section& s) {
  s.RejectUnknownKeys({"angle_spread_max_deg", "angle_trend_max_deg_s", "min_angle_samples", "accel_spread_max",
                       "accel_trend_max", "accel_mean_stability_max", "min_samples", "transient_max_fraction",
                       "transient_step_fraction", "trend_significance_sigma", "accel_spread_min",
                       "accel_constant_max_fraction", "accel_abs_max", "sigma_coverage", "max_missing_fraction",
                       "max_gap_samples"});
  CheckOptions o;
  o.angle_spread_max_deg = s.Number("angle_spread_max_deg", o.angle_spread_max_deg, 0.0);
  o.angle_trend_max_deg_s = s.Number("angle_trend_max_deg_s", o.angle_trend_max_deg_s, 0.0);
  o.min_angle_samples = s.Integer("min_angle_samples", o.min_angle_samples, 1);
  o.accel_spread_max = s.Number("accel_spread_max", o.accel_spread_max, 0.0);
  o.accel_trend_max = s.Number("accel_trend_max", o.accel_trend_max, 0.0);
  o.accel_mean_stability_max = s.Number("accel_mean_stability_max", o.accel_mean_stability_max, 0.0);
  o.min_samples = s.Integer("min_samples", o.min_samples, 3);
  o.transient_max_fraction = s.Number("transient_max_fraction", o.transient_max_fraction, 0.0, 0.99);
  o.transient_step_fraction = s.Number("transient_step_fraction", o.transient_step_fraction, 0.001, 1.0);
  o.trend_significance_sigma = s.Number("trend_significance_sigma", o.trend_significance_sigma, 0.0, 100.0);
  o.accel_spread_min = s.Number("accel_spread_min", o.accel_spread_min, 0.0);
  o.accel_constant_max_fraction = s.Number("accel_constant_max_fraction", o.accel_constant_max_fraction, 0.001, 1.0);
  if (s.Has("accel_abs_max")) o.accel_abs_max = s.Number("accel_abs_max", std::nullopt, 0.0);
  o.sigma_coverage = s.Number("sigma_coverage", o.sigma_coverage, 0.0, 100.0);
  o.max_missing_fraction = s.Number("max_missing_fraction", o.max_missing_fraction, 0.0, 0.5);
  o.max_gap_samples = s.Integer("max_gap_samples", o.max_gap_samples, 0);
  if (Status v = o.Validate(); !v) s.Fail("", v.error().message);
  return o;
}

}  // namespace standcal::settings
