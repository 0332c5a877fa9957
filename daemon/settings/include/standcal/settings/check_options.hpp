#pragma once
// `checks:` — the limits of the raw-data checks of every dwell
// (standcal/checks/position_checks.hpp, MODEL.md §7).
#include <limits>
#include <string>

#include "standcal/common/result.hpp"

namespace standcal::config {
class Section;
}

namespace standcal::settings {

// Limits for the checks. Accelerometer quantities are in the block's configured
// unit (`block.unit`: m/s2, g or counts), so their defaults only suit m/s2 with
// a navigation-grade block; set them for the block at hand.
struct CheckOptions {
  // Angles (degrees, from the turntable encoders).
  double angle_spread_max_deg = 1e-3;   // std dev of α and of β readings
  double angle_trend_max_deg_s = 1e-5;  // |slope| of α(t), β(t)
  long min_angle_samples = 5;           // encoder reads per dwell
  // Accelerometers (block unit).
  double accel_spread_max = 1e-3;          // std dev after the transient cut
  double accel_trend_max = 1e-5;           // |slope| per second after the cut
  double accel_mean_stability_max = 2e-5;  // |mean(1st half) − mean(2nd half)| after the cut
  long min_samples = 200;                  // accelerometer samples kept after the cut
  // Transient cut search (see FindTransientCut).
  double transient_max_fraction = 0.5;    // the cut may drop at most this fraction of the dwell
  double transient_step_fraction = 0.02;  // candidate cuts every this fraction of the dwell
  // A slope counts as a trend only if it is both larger than this many of its
  // standard errors (statistically significant) and larger than the limit
  // (practically significant). See docs/daemon.md.
  double trend_significance_sigma = 3.0;
  // Plausibility (plausibility_check.hpp). A real accelerometer always shows
  // noise: a channel whose spread is not above accel_spread_min, or that
  // repeats one value for more than accel_constant_max_fraction of the dwell
  // in a row, is frozen or saturated. accel_abs_max (block unit): a sample at
  // or beyond it is at the converter's limit; NaN = the frame's own limit
  // (int32 counts × |block.scale|), filled in when the configuration loads.
  double accel_spread_min = 0.0;
  double accel_constant_max_fraction = 0.25;
  double accel_abs_max = std::numeric_limits<double>::quiet_NaN();
  // σ must cover at least this many standard errors of each accelerometer's
  // mean (spread / √samples kept): the white noise of one dwell is a floor
  // under what σ has to bound (plausibility_check.hpp).
  double sigma_coverage = 3.0;
  // Losses the estimate tolerates (docs/daemon.md §1, "Lost samples"):
  // samples missing from a dwell by the block's counter — bad checksums,
  // counter gaps, host buffer overflow — at most this fraction of the
  // dwell's samples, in gaps of at most max_gap_samples each; the mean of
  // the samples kept is used. Samples the block flagged invalid are never
  // tolerated (that loss depends on the signal).
  double max_missing_fraction = 0.01;
  long max_gap_samples = 10;

  // "" when consistent, else what is wrong (for people).
  [[nodiscard]] Status Validate() const;
  // Reads the `checks:` mapping; keys absent keep the defaults above. Unknown
  // keys and out-of-range values throw config::ConfigError (start-up only).
  static CheckOptions FromYaml(const config::Section& checks);
};

}  // namespace standcal::settings
