#pragma once
// The overlapping Allan deviation of a uniformly sampled series (IEEE Std
// 952-1997, Annex C; Riley, "Handbook of Frequency Stability Analysis", NIST
// SP 1065, §5.2.4). For averaging time τ = m / rate:
//
//   σ²_A(τ) = 1 / (2 m² (N − 2m + 1)) · Σ_{j=0}^{N−2m} (Σ_{i=j}^{j+m−1} (y_{i+m} − y_i))²,
//
// i.e. half the mean squared difference of two adjacent τ-averages, over every
// start j (overlapping). For white noise of standard deviation s, σ_A(τ) =
// s/√m: the standard error of one τ-average. For a linear drift of slope d
// (per second), σ_A(τ) = d·τ/√2. docs/estimator.md §Accuracy-driven runs.
#include <vector>

namespace standcal::checks {

// σ_A at each τ of `taus_s` (seconds) for `samples` taken at `rate_hz`;
// m = round(τ·rate) samples per average. NaN for a τ with m < 1 or N < 2m
// (fewer than two averages fit), or a rate ≤ 0.
std::vector<double> AllanDeviation(const std::vector<double>& samples, double rate_hz,
                                   const std::vector<double>& taus_s);

}  // namespace standcal::checks
