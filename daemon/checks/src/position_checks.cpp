#include "standcal/checks/position_checks.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <cstdio>

namespace standcal::checks {

namespace {

std::string Fmt(double v) { return fmt::format("{:.3g}", v); }

// Two-pass statistics on centred data: readings near 9.8 m/s² vary by 1e-6
// relative, so raw sums of squares would lose most of the digits.
SeriesStats StatsOf(const double* t, const double* v, std::size_t n) {
  SeriesStats s;
  s.count = n;
  if (n == 0) return s;
  s.t_first = t[0];
  s.t_last = t[n - 1];
  double tm = 0, vm = 0;
  for (std::size_t i = 0; i < n; ++i) {
    tm += t[i];
    vm += v[i];
  }
  tm /= static_cast<double>(n);
  vm /= static_cast<double>(n);
  s.mean = vm;
  if (n < 2) return s;
  double sxx = 0, sxy = 0, syy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dt = t[i] - tm, dv = v[i] - vm;
    sxx += dt * dt;
    sxy += dt * dv;
    syy += dv * dv;
  }
  s.spread = std::sqrt(syy / static_cast<double>(n - 1));
  if (sxx <= 0) return s;  // all samples at one instant: no slope
  s.slope = sxy / sxx;
  if (n < 3) return s;
  const double residual = std::max(0.0, syy - s.slope * sxy);
  s.slope_stderr = std::sqrt(residual / static_cast<double>(n - 2) / sxx);
  return s;
}

Status CheckSeriesShape(std::span<const double> t, std::span<const double> v, const char* what) {
  if (t.size() != v.size())
    return MakeError(Error::Code::kInvalidArgument, std::string(what) + ": " + std::to_string(t.size()) +
                                                        " times but " + std::to_string(v.size()) + " values");
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]) || !std::isfinite(v[i]))
      return MakeError(Error::Code::kInvalidArgument,
                       std::string(what) + ": non-finite sample at index " + std::to_string(i));
    if (i > 0 && t[i] < t[i - 1])
      return MakeError(Error::Code::kInvalidArgument,
                       std::string(what) + ": time decreases at index " + std::to_string(i));
  }
  return OkStatus();
}

// Maps each reading to within ±180° of the first one.
std::vector<double> Unwrap(const std::vector<double>& deg) {
  std::vector<double> out(deg);
  if (out.empty()) return out;
  const double ref = out[0];
  for (double& a : out) {
    const double d = std::remainder(a - ref, 360.0);  // in [−180, 180]
    a = ref + d;
  }
  return out;
}

void CheckAngle(const char* name, const SeriesStats& s, const settings::CheckOptions& o,
                std::vector<std::string>& failures) {
  const std::string n = name;
  if (static_cast<long>(s.count) < o.min_angle_samples) {
    failures.push_back(n + ": " + std::to_string(s.count) + " encoder readings < min_angle_samples " +
                       std::to_string(o.min_angle_samples));
    return;
  }
  if (s.spread > o.angle_spread_max_deg)
    failures.push_back(n + ": spread " + Fmt(s.spread) + " deg > angle_spread_max_deg " + Fmt(o.angle_spread_max_deg));
  if (HasSignificantTrend(s, o.angle_trend_max_deg_s, o.trend_significance_sigma))
    failures.push_back(n + ": trend " + Fmt(s.slope) + " ± " + Fmt(s.slope_stderr) +
                       " deg/s exceeds angle_trend_max_deg_s " + Fmt(o.angle_trend_max_deg_s));
}

}  // namespace

Result<SeriesStats> ComputeStats(std::span<const double> t, std::span<const double> v) {
  if (Status st = CheckSeriesShape(t, v, "series"); !st) return st.error();
  return StatsOf(t.data(), v.data(), t.size());
}

bool HasSignificantTrend(const SeriesStats& s, double limit, double sigma) {
  if (!std::isfinite(s.slope)) return false;
  const double magnitude = std::abs(s.slope);
  if (magnitude <= limit) return false;
  // Without a standard error (2 points) the slope alone decides: a short dwell
  // proves nothing about stability.
  if (!std::isfinite(s.slope_stderr)) return true;
  return magnitude > sigma * s.slope_stderr;
}

Result<TransientCut> FindTransientCut(std::span<const double> t, std::span<const double> v,
                                      const settings::CheckOptions& o) {
  if (Status st = CheckSeriesShape(t, v, "accelerometer series"); !st) return st.error();
  TransientCut cut;
  const std::size_t n = t.size();
  if (n == 0) return cut;
  const double t0 = t.front(), duration = t.back() - t.front();
  const double step = o.transient_step_fraction * duration;
  // Candidate k drops the samples before t0 + k·step; k stops when the cut would
  // drop more than transient_max_fraction of the dwell.
  const int max_k =
      (step > 0) ? static_cast<int>(std::floor(o.transient_max_fraction / o.transient_step_fraction + 1e-9)) : 0;
  std::size_t first = 0;
  for (int k = 0; k <= max_k; ++k) {
    const double cut_time = t0 + k * step;
    while (first < n && t[first] < cut_time) ++first;
    const std::size_t kept = n - first;
    cut.candidates_tried = k + 1;
    cut.first_kept = first;
    cut.cut_s = (first < n ? t[first] : t.back()) - t0;
    cut.kept = StatsOf(t.data() + first, v.data() + first, kept);
    const std::size_t half = kept / 2;
    if (half >= 1) {
      const SeriesStats a = StatsOf(t.data() + first, v.data() + first, half);
      const SeriesStats b = StatsOf(t.data() + first + half, v.data() + first + half, kept - half);
      cut.half_mean_difference = b.mean - a.mean;
    } else {
      cut.half_mean_difference = kNaN;
    }
    if (static_cast<long>(kept) < o.min_samples) break;  // later cuts keep even fewer
    const bool trend = HasSignificantTrend(cut.kept, o.accel_trend_max, o.trend_significance_sigma);
    const bool stable = std::abs(cut.half_mean_difference) <= o.accel_mean_stability_max;
    if (!trend && stable) {
      cut.found = true;
      return cut;
    }
  }
  return cut;
}

PositionSeries MakePositionSeries(const std::vector<drivers::EncoderReading>& angles,
                                  const std::vector<drivers::BlockSample>& samples,
                                  std::chrono::steady_clock::time_point origin) {
  auto seconds = [&](std::chrono::steady_clock::time_point tp) {
    return std::chrono::duration<double>(tp - origin).count();
  };
  PositionSeries s;
  s.angle_t_s.reserve(angles.size());
  s.alpha_deg.reserve(angles.size());
  s.beta_deg.reserve(angles.size());
  for (const auto& a : angles) {
    s.angle_t_s.push_back(seconds(a.time));
    s.alpha_deg.push_back(a.angles.alpha_deg);
    s.beta_deg.push_back(a.angles.beta_deg);
  }
  s.accel_t_s.reserve(samples.size());
  for (auto& channel : s.accel) channel.reserve(samples.size());
  s.temperature_c.reserve(samples.size());
  for (const auto& b : samples) {
    s.accel_t_s.push_back(seconds(b.time));
    for (int p = 0; p < kNumAccelerometers; ++p) s.accel[p].push_back(b.reading[p]);
    s.temperature_c.push_back(b.temperature_c);
  }
  return s;
}

Result<PositionCheckResult> CheckPosition(const PositionSeries& series, const settings::CheckOptions& o) {
  if (Status st = CheckSeriesShape(series.angle_t_s, series.alpha_deg, "alpha"); !st) return st.error();
  if (Status st = CheckSeriesShape(series.angle_t_s, series.beta_deg, "beta"); !st) return st.error();
  if (!series.temperature_c.empty() && series.temperature_c.size() != series.accel_t_s.size())
    return MakeError(Error::Code::kInvalidArgument, "temperature: " + std::to_string(series.temperature_c.size()) +
                                                        " values for " + std::to_string(series.accel_t_s.size()) +
                                                        " samples");

  PositionCheckResult r;
  const std::vector<double> alpha = Unwrap(series.alpha_deg), beta = Unwrap(series.beta_deg);
  r.alpha = StatsOf(series.angle_t_s.data(), alpha.data(), alpha.size());
  r.beta = StatsOf(series.angle_t_s.data(), beta.data(), beta.size());
  CheckAngle("alpha", r.alpha, o, r.failures);
  CheckAngle("beta", r.beta, o, r.failures);

  for (int p = 0; p < kNumAccelerometers; ++p) {
    const std::string name = "accelerometer " + std::to_string(p + 1);
    const auto& v = series.accel[p];
    Result<TransientCut> cut = FindTransientCut(series.accel_t_s, v, o);
    if (!cut) return MakeError(cut.error().code, name + ": " + cut.error().message);
    AccelCheck& a = r.accel[p];
    a.cut = std::move(cut).value();
    a.full = StatsOf(series.accel_t_s.data(), v.data(), v.size());
    const SeriesStats& k = a.cut.kept;
    if (static_cast<long>(k.count) < o.min_samples) {
      r.failures.push_back(name + ": " + std::to_string(k.count) + " samples kept < min_samples " +
                           std::to_string(o.min_samples));
      continue;
    }
    if (!a.cut.found)
      r.failures.push_back(name + ": no reliable interval within transient_max_fraction " +
                           Fmt(o.transient_max_fraction) + " (at the latest cut " + Fmt(a.cut.cut_s) + " s: trend " +
                           Fmt(k.slope) + " ± " + Fmt(k.slope_stderr) + "/s, half-mean difference " +
                           Fmt(a.cut.half_mean_difference) + ")");
    if (k.spread > o.accel_spread_max)
      r.failures.push_back(name + ": spread " + Fmt(k.spread) + " > accel_spread_max " + Fmt(o.accel_spread_max));
    if (a.cut.found) continue;  // trend and stability hold by construction
    if (HasSignificantTrend(k, o.accel_trend_max, o.trend_significance_sigma))
      r.failures.push_back(name + ": trend " + Fmt(k.slope) + " ± " + Fmt(k.slope_stderr) +
                           "/s exceeds accel_trend_max " + Fmt(o.accel_trend_max));
    if (!(std::abs(a.cut.half_mean_difference) <= o.accel_mean_stability_max))
      r.failures.push_back(name + ": half-mean difference " + Fmt(a.cut.half_mean_difference) +
                           " > accel_mean_stability_max " + Fmt(o.accel_mean_stability_max));
  }

  if (!series.temperature_c.empty()) {
    double sum = 0;
    for (double c : series.temperature_c) sum += c;
    r.temperature_mean_c = sum / static_cast<double>(series.temperature_c.size());
  }
  r.passed = r.failures.empty();
  return r;
}

std::string AngleCoverageProblem(std::span<const double> t, double window_start_s, double window_end_s,
                                 double max_gap_s) {
  if (t.empty()) return "no encoder readings";
  if (t.front() > window_start_s + max_gap_s)
    return "the first encoder reading is " + Fmt(t.front() - window_start_s) +
           " s after the start of the samples used (at most " + Fmt(max_gap_s) + " s)";
  if (t.back() < window_end_s - max_gap_s)
    return "the last encoder reading is " + Fmt(window_end_s - t.back()) +
           " s before the end of the samples used (at most " + Fmt(max_gap_s) + " s)";
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (t[i] < window_start_s || t[i - 1] > window_end_s) continue;  // the gap lies outside the window
    if (t[i] - t[i - 1] > max_gap_s)
      return "no encoder reading for " + Fmt(t[i] - t[i - 1]) + " s at " + Fmt(t[i - 1]) + " s of the dwell (at most " +
             Fmt(max_gap_s) + " s)";
  }
  return "";
}

BlockSettleStep CompareSettleWindows(const std::array<double, kNumAccelerometers>& previous,
                                     const std::array<double, kNumAccelerometers>& current, double max_change) {
  BlockSettleStep step;
  step.settled = true;
  double worst = -1;
  for (int k = 0; k < kNumAccelerometers; ++k) {
    const double d = current[k] - previous[k];
    if (!std::isfinite(d)) {  // never "settled" on a NaN: it compares false
      step.settled = false;
      step.worst = k;
      step.change = kNaN;
      return step;
    }
    if (std::abs(d) > worst) {
      worst = std::abs(d);
      step.worst = k;
      step.change = d;
    }
    if (!(std::abs(d) <= max_change)) step.settled = false;
  }
  return step;
}

}  // namespace standcal::checks
