// The overlapping Allan deviation: see allan_deviation.hpp.
#include "standcal/checks/allan_deviation.hpp"

#include <cmath>
#include <limits>

namespace standcal::checks {

std::vector<double> AllanDeviation(const std::vector<double>& samples, double rate_hz,
                                   const std::vector<double>& taus_s) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> out(taus_s.size(), nan);
  const long n = long(samples.size());
  if (!(rate_hz > 0) || n == 0) return out;
  // Prefix sums about the first sample (keeps the differences well conditioned
  // for a large constant offset such as ĝ): S[k] = Σ_{i<k} (y_i − y_0).
  std::vector<long double> prefix(size_t(n) + 1, 0.0L);
  for (long i = 0; i < n; ++i)
    prefix[size_t(i) + 1] = prefix[size_t(i)] + (long double)(samples[size_t(i)] - samples[0]);
  for (size_t t = 0; t < taus_s.size(); ++t) {
    const long m = std::lround(taus_s[t] * rate_hz);
    if (m < 1 || n < 2 * m) continue;
    long double sum = 0;
    for (long j = 0; j + 2 * m <= n; ++j) {
      // Σ_{i=j}^{j+m−1} (y_{i+m} − y_i) = (S[j+2m] − S[j+m]) − (S[j+m] − S[j]).
      const long double d =
          (prefix[size_t(j + 2 * m)] - prefix[size_t(j + m)]) - (prefix[size_t(j + m)] - prefix[size_t(j)]);
      sum += d * d;
    }
    const long double terms = (long double)(n - 2 * m + 1);
    out[t] = double(std::sqrt(sum / (2.0L * (long double)m * (long double)m * terms)));
  }
  return out;
}

}  // namespace standcal::checks
