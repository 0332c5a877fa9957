#pragma once
// Thread-safe bookkeeping of a controller link's IoStats (requests, errors,
// latency, reconnects), shared by the turntable protocols.
#include <chrono>
#include <mutex>

#include "standcal/common/result.hpp"
#include "standcal/drivers/turntable.hpp"

namespace standcal::drivers {

class IoStatsRecorder {
 public:
  void Ok(bool write, std::chrono::steady_clock::time_point start);
  void Failed(const Error& e);
  void Reconnected();
  IoStats Get() const;

 private:
  mutable std::mutex mutex_;
  IoStats stats_;
};

}  // namespace standcal::drivers
