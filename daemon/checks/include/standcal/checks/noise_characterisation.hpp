#pragma once
// The block's noise, characterised at one position before an accuracy-driven
// run (`accuracy:`, docs/estimator.md §Accuracy-driven runs): the overlapping
// Allan deviation of each accelerometer at the candidate dwells and its drift
// (least-squares slope), in fractions of ĝ; and from them the σ a dwell of
// length T guarantees with a coverage factor k:
//
//   σ(T) = k · max_p σ_A,p(T) + max_p |drift_p| · horizon + floor
//
// (drift_p counted when significant, see MaxDrift)
//
// (horizon: the predicted run duration; floor: half a count of the block's
// resolution). A coverage-factor bound on the noise, not a worst-case one;
// the run's consistency test checks it on the run's own data.
#include <array>
#include <string>
#include <vector>

namespace standcal::checks {

struct NoiseCharacterisation {
  double duration_s = 0;                          // stand seconds recorded
  double rate_hz = 0;                             // the samples' rate
  long samples = 0;                               // per accelerometer
  std::vector<double> taus_s;                     // the averaging times (the candidate dwells)
  std::array<std::vector<double>, 3> allan;       // per accelerometer, per τ, fractions of ĝ
  std::array<double, 3> drift_per_s{0, 0, 0};     // fitted slope, fractions of ĝ per stand second
  std::array<double, 3> drift_se_per_s{0, 0, 0};  // its standard error (white-noise residuals)
  double floor = 0;                               // fractions of ĝ: the resolution term of σ
  // The samples the deviations come from (per accelerometer, fractions of ĝ):
  // σ_A at a dwell off taus_s (the continuous dwell search) is computed from them.
  std::array<std::vector<double>, 3> series;
  // The largest σ_A over the accelerometers at taus_s[i] (NaN if any is NaN).
  double MaxAllan(size_t i) const;
  // The largest σ_A over the accelerometers at any τ (the same deviation as
  // at taus_s; NaN where fewer than two averages of τ fit).
  double MaxAllanAt(double tau_s) const;
  // The largest |drift| that is significant: beyond kDriftSignificance of its
  // standard errors (the position checks' trend rule); a slope within them is
  // the fit's own noise and counts as 0 (docs/estimator.md says what that leaves out).
  static constexpr double kDriftSignificance = 3.0;
  double MaxDrift() const;
  std::string BriefReport() const;
};

// From `samples` (per accelerometer, fractions of ĝ, uniformly at `rate_hz`).
NoiseCharacterisation CharacteriseNoise(const std::array<std::vector<double>, 3>& samples, double rate_hz,
                                        const std::vector<double>& taus_s, double floor);

// σ(T) for taus_s[i] = T with coverage factor k over a run of `horizon_s` stand seconds.
double GuaranteedSigma(const NoiseCharacterisation& noise, size_t tau_index, double coverage, double horizon_s);
// The same for a dwell of any length (σ_A from the kept series).
double GuaranteedSigmaAt(const NoiseCharacterisation& noise, double dwell_s, double coverage, double horizon_s);

}  // namespace standcal::checks
