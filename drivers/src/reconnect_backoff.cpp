#include "standcal/drivers/reconnect_backoff.hpp"

#include <algorithm>
#include <chrono>
#include <thread>

namespace standcal::drivers {

Status ConnectWithBackoff(const ReconnectOptions& rc, const std::function<Status()>& connect_once,
                          const std::function<bool()>& should_abort, const std::string& where) {
  using Clock = std::chrono::steady_clock;
  int delay = rc.initial_ms;
  Error last;
  for (int attempt = 1; attempt <= rc.attempts; ++attempt) {
    Status s = connect_once();
    if (s.ok()) return s;
    last = s.error();
    if (last.code == Error::Code::kInvalidArgument || attempt == rc.attempts) break;
    // Back off; the abort hook can end the wait.
    const auto until = Clock::now() + std::chrono::milliseconds(delay);
    while (Clock::now() < until) {
      if (should_abort && should_abort())
        return MakeError(Error::Code::kCancelled, where + ": reconnect cancelled; last error: " + last.message);
      std::this_thread::sleep_for(std::min<Clock::duration>(std::chrono::milliseconds(20), until - Clock::now()));
    }
    delay = std::min(rc.max_ms, std::max(1, delay * 2));
  }
  if (last.code != Error::Code::kInvalidArgument)
    last.message += " (gave up after " + std::to_string(rc.attempts) + " attempt" + (rc.attempts == 1 ? "" : "s") + ")";
  return last;
}

}  // namespace standcal::drivers
