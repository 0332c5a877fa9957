#pragma once
// Raw-data checks of one dwell at one calibration position (MODEL.md §7, the
// paper's §5): the angle readings must be stable and trend-free (the block is
// fixed with respect to the Earth), and each accelerometer's mean must be taken
// only from the time after its initial thermal transient.
//
// Everything here is pure computation on in-memory series: no I/O, no clocks,
// no throws (except Options loading from YAML, which throws ConfigError at
// start-up like every other config loader).
#include <array>
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "standcal/common/result.hpp"
#include "standcal/drivers/accelerometer_block.hpp"
#include "standcal/drivers/turntable.hpp"
#include "standcal/settings/check_options.hpp"

namespace standcal::checks {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr int kNumAccelerometers = 3;

// Summary statistics of one series (t in seconds, any origin).
struct SeriesStats {
  std::size_t count = 0;
  double mean = kNaN;
  double spread = kNaN;        // sample standard deviation about the mean (n−1)
  double slope = kNaN;         // least-squares slope, value unit per second
  double slope_stderr = kNaN;  // its standard error, assuming independent noise
  double t_first = kNaN;       // first and last sample time
  double t_last = kNaN;
  double duration() const { return t_last - t_first; }
};

// Statistics of (t[i], v[i]). Sizes must match (else kInvalidArgument); fewer
// than 2 points leave spread NaN, fewer than 3 leave slope_stderr NaN, all-equal
// times leave slope NaN. Non-finite values are an error (kInvalidArgument).
Result<SeriesStats> ComputeStats(std::span<const double> t, std::span<const double> v);

// True when `stats` shows a trend: |slope| > limit AND |slope| > sigma·stderr.
// A NaN slope (too few points) is not a trend; too few points is checked apart.
bool HasSignificantTrend(const SeriesStats& stats, double limit, double sigma);

// The thermal-transient cut of one accelerometer series.
struct TransientCut {
  bool found = false;                  // a reliable interval was found within transient_max_fraction
  std::size_t first_kept = 0;          // index of the first sample kept
  double cut_s = 0;                    // seconds from the first sample to the cut
  SeriesStats kept;                    // statistics of the kept samples (of the latest
                                       // candidate tried when !found)
  double half_mean_difference = kNaN;  // mean(2nd half) − mean(1st half) of the kept samples
  int candidates_tried = 0;
};

// Scans candidate cut times t0 + k·step·T (T = dwell duration, k = 0, 1, …, up
// to transient_max_fraction·T) and returns the first from which the remaining
// samples (a) number at least min_samples, (b) have no significant trend
// (HasSignificantTrend with accel_trend_max), and (c) have a stable mean: the
// means of their first and second halves differ by at most
// accel_mean_stability_max. Requiring (c) as well as (b) catches a decaying
// transient whose tail still bends the first half while the overall slope is
// small. t must be non-decreasing and sizes must match (else an error).
Result<TransientCut> FindTransientCut(std::span<const double> t, std::span<const double> v,
                                      const settings::CheckOptions& options);

// The raw data of one dwell. Times are seconds from any common origin.
struct PositionSeries {
  std::vector<double> angle_t_s;
  std::vector<double> alpha_deg;
  std::vector<double> beta_deg;
  std::vector<double> accel_t_s;
  std::array<std::vector<double>, kNumAccelerometers> accel;
  std::vector<double> temperature_c;  // one per accel sample, may be empty
};

// Converts driver samples to a series, times in seconds since `origin`.
PositionSeries MakePositionSeries(const std::vector<drivers::EncoderReading>& angles,
                                  const std::vector<drivers::BlockSample>& samples,
                                  std::chrono::steady_clock::time_point origin);

struct AccelCheck {
  SeriesStats full;  // the whole dwell, for the record
  TransientCut cut;  // cut.kept is what the calibration uses
  double mean() const { return cut.kept.mean; }
};

struct PositionCheckResult {
  SeriesStats alpha;  // angle readings unwrapped around the first reading
  SeriesStats beta;
  std::array<AccelCheck, kNumAccelerometers> accel;
  double temperature_mean_c = kNaN;
  bool passed = false;
  // One line per failed check, naming the quantity, its value and the limit,
  // e.g. "accelerometer 2: spread 1.3e-03 > accel_spread_max 1.0e-03".
  std::vector<std::string> failures;
};

// One step of the block-settle test (RunOptions::block_settle_*): the means
// of two consecutive windows of every accelerometer. A decaying transient
// r·e^(−t/τ) changes a window mean by r·(1 − e^(−W/τ)) from one window of
// length W to the next, so "no accelerometer changed by more than
// max_change" bounds what is left of it (for W ≳ τ, to about 1.6·max_change).
struct BlockSettleStep {
  bool settled = false;
  int worst = 0;         // 0-based accelerometer with the largest |change|
  double change = kNaN;  // its current − previous (NaN if a mean is not finite)
};
BlockSettleStep CompareSettleWindows(const std::array<double, kNumAccelerometers>& previous,
                                     const std::array<double, kNumAccelerometers>& current, double max_change);

// Runs every check. Failed checks are values (passed = false, failures filled);
// only malformed input (mismatched sizes, decreasing time) is an error.
// Angles are unwrapped to within ±180° of the first reading before statistics,
// so a position at 0°/360° reading 359.9999 and 0.0001 is not a 360° spread.
Result<PositionCheckResult> CheckPosition(const PositionSeries& series, const settings::CheckOptions& options);

// Do the encoder readings (series.angle_t_s, in the samples' time base) cover
// the accelerometer interval the calibration uses, [window_start_s,
// window_end_s]? The angle statistics can only vouch for the stand during
// that interval if readings bracket it — one at most `max_gap_s` after its
// start and one at most `max_gap_s` before its end — with no gap between
// consecutive readings inside it longer than `max_gap_s`. They do not when
// the host fell behind the block stream (buffered samples read late, so the
// encoders were read after the stand time of the samples): a creep that
// stopped in the meantime would then go unseen. "" when covered, else why.
std::string AngleCoverageProblem(std::span<const double> angle_t_s, double window_start_s, double window_end_s,
                                 double max_gap_s);

}  // namespace standcal::checks
