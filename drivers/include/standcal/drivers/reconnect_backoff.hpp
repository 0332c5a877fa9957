#pragma once
// Re-making a lost controller connection with exponential back-off
// (turntable.reconnect, docs/protocols.md §3), shared by the protocols.
#include <functional>
#include <string>

#include "standcal/common/result.hpp"

namespace standcal::drivers {

struct ReconnectOptions {
  int initial_ms = 200;  // first back-off delay, doubled per attempt
  int max_ms = 5000;     // back-off cap
  int attempts = 5;      // connection attempts per operation before giving up
};

// Calls `connect_once` up to options.attempts times, sleeping initial_ms,
// 2·initial_ms, ... (at most max_ms) in between; `should_abort` (may be
// empty) is polled during the sleeps and ends the wait with kCancelled. A
// kInvalidArgument from connect_once is final. The last error gets
// "(gave up after N attempts)".
Status ConnectWithBackoff(const ReconnectOptions& options, const std::function<Status()>& connect_once,
                          const std::function<bool()>& should_abort, const std::string& where);

}  // namespace standcal::drivers
