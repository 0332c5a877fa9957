// The block's noise and the σ a dwell guarantees: see noise_characterisation.hpp.
#include "standcal/checks/noise_characterisation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "standcal/checks/allan_deviation.hpp"

namespace standcal::checks {

namespace {
// Least-squares slope of v against sample index / rate, and its standard error.
void FitSlope(const std::vector<double>& v, double rate_hz, double& slope, double& se) {
  const size_t n = v.size();
  slope = se = 0;
  if (n < 3) return;
  const double tm = (double(n) - 1) / 2;
  double vm = 0;
  for (double x : v) vm += x;
  vm /= double(n);
  double sxx = 0, sxy = 0;
  for (size_t i = 0; i < n; ++i) {
    sxx += (double(i) - tm) * (double(i) - tm);
    sxy += (double(i) - tm) * (v[i] - vm);
  }
  const double b = sxy / sxx;  // per sample
  double ssr = 0;
  for (size_t i = 0; i < n; ++i) {
    const double r = v[i] - vm - b * (double(i) - tm);
    ssr += r * r;
  }
  slope = b * rate_hz;
  se = std::sqrt(ssr / double(n - 2) / sxx) * rate_hz;
}
}  // namespace

double NoiseCharacterisation::MaxAllan(size_t i) const {
  double m = 0;
  for (const auto& a : allan) {
    if (i >= a.size() || !std::isfinite(a[i])) return std::numeric_limits<double>::quiet_NaN();
    m = std::max(m, a[i]);
  }
  return m;
}

double NoiseCharacterisation::MaxAllanAt(double tau_s) const {
  double m = 0;
  for (const auto& v : series) {
    const double a = AllanDeviation(v, rate_hz, {tau_s})[0];
    if (!std::isfinite(a)) return std::numeric_limits<double>::quiet_NaN();
    m = std::max(m, a);
  }
  return m;
}

double NoiseCharacterisation::MaxDrift() const {
  double m = 0;
  for (size_t p = 0; p < 3; ++p)
    if (std::abs(drift_per_s[p]) > kDriftSignificance * drift_se_per_s[p]) m = std::max(m, std::abs(drift_per_s[p]));
  return m;
}

std::string NoiseCharacterisation::BriefReport() const {
  std::string s = fmt::format(
      "noise characterised over {:.0f} s ({} samples per accelerometer at {:g} Hz): drift ≤ "
      "{:.3g} ĝ/s",
      duration_s, samples, rate_hz, MaxDrift());
  for (size_t i = 0; i < taus_s.size(); ++i)
    s += fmt::format("{} σ_A({:g} s) = {:.3g}", i == 0 ? ";" : ",", taus_s[i], MaxAllan(i));
  return s;
}

NoiseCharacterisation CharacteriseNoise(const std::array<std::vector<double>, 3>& samples, double rate_hz,
                                        const std::vector<double>& taus_s, double floor) {
  NoiseCharacterisation n;
  n.rate_hz = rate_hz;
  n.samples = long(samples[0].size());
  for (const auto& s : samples) n.samples = std::min(n.samples, long(s.size()));
  n.duration_s = rate_hz > 0 ? double(n.samples) / rate_hz : 0;
  n.taus_s = taus_s;
  n.floor = floor;
  for (int p = 0; p < 3; ++p) {
    const std::vector<double> v(samples[p].begin(), samples[p].begin() + n.samples);
    n.allan[p] = AllanDeviation(v, rate_hz, taus_s);
    FitSlope(v, rate_hz, n.drift_per_s[p], n.drift_se_per_s[p]);
    n.series[size_t(p)] = v;
  }
  return n;
}

double GuaranteedSigma(const NoiseCharacterisation& noise, size_t tau_index, double coverage, double horizon_s) {
  return coverage * noise.MaxAllan(tau_index) + noise.MaxDrift() * horizon_s + noise.floor;
}

double GuaranteedSigmaAt(const NoiseCharacterisation& noise, double dwell_s, double coverage, double horizon_s) {
  return coverage * noise.MaxAllanAt(dwell_s) + noise.MaxDrift() * horizon_s + noise.floor;
}

}  // namespace standcal::checks
