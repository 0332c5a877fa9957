#include "standcal/drivers/io_stats_recorder.hpp"

#include <algorithm>

namespace standcal::drivers {

void IoStatsRecorder::Ok(bool write, std::chrono::steady_clock::time_point start) {
  std::lock_guard lock(mutex_);
  (write ? stats_.writes_ok : stats_.reads_ok)++;
  stats_.last_latency_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  stats_.max_latency_ms = std::max(stats_.max_latency_ms, stats_.last_latency_ms);
}

void IoStatsRecorder::Failed(const Error& e) {
  std::lock_guard lock(mutex_);
  ++stats_.errors;
  stats_.last_error = std::string(ToString(e.code)) + ": " + e.message;
}

void IoStatsRecorder::Reconnected() {
  std::lock_guard lock(mutex_);
  ++stats_.reconnects;
}

IoStats IoStatsRecorder::Get() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace standcal::drivers
