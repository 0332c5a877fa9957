#include "store_attempt.hpp"

#include <cmath>

#include "console.hpp"

namespace standcal::run {

Status StoreAttempt(RunSession& s, const store::PlannedPosition& p, size_t positions, int attempt,
                    const std::string& started_utc, const checks::PositionCheckResult& check,
                    const checks::PositionSeries& raw) {
  const drivers::AnglePair reached{check.alpha.mean, check.beta.mean};
  const store::MeasuredPosition record =
      store::MakeMeasuredPosition(p, attempt, reached, check, started_utc, store::UtcNowIso8601());
  if (auto st = s.store->StorePosition(record, s.config.store.store_raw_samples ? &raw : nullptr); !st.ok()) return st;
  PrintStoredAttempt(s, p, positions, attempt, check.passed, check.failures.empty() ? "" : check.failures[0]);
  return OkStatus();
}

Status StoreFailedAttempt(RunSession& s, const store::PlannedPosition& p, size_t positions, int attempt,
                          const std::string& started_utc, const std::string& why) {
  checks::PositionCheckResult none;
  none.passed = false;
  none.failures = {why};
  const store::MeasuredPosition record =
      store::MakeMeasuredPosition(p, attempt, {std::nan(""), std::nan("")}, none, started_utc, store::UtcNowIso8601());
  if (auto st = s.store->StorePosition(record); !st.ok()) return st;
  PrintStoredAttempt(s, p, positions, attempt, false, why);
  return OkStatus();
}

}  // namespace standcal::run
