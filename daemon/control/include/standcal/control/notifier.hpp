#pragma once
// systemd service notification (sd_notify): READY=1 once the daemon is up,
// STATUS=<one line> for `systemctl status`, WATCHDOG=1 from the main loop, and
// STOPPING=1 on shutdown.
//
// Every call is a no-op returning ok when NOTIFY_SOCKET is unset (started from a
// shell or a test), so the run loop calls these unconditionally.
//
// The watchdog is fed from the run loop itself, not from a helper thread: a
// hung run loop (a driver stuck in a blocking call) must stop the pings so that
// systemd restarts the service (WatchdogSec= in standcal.service).
#include <chrono>
#include <optional>
#include <string>

#include "standcal/common/result.hpp"

namespace standcal::control {

class Notifier {
 public:
  using Clock = std::chrono::steady_clock;

  // Reads NOTIFY_SOCKET and, via sd_watchdog_enabled, WATCHDOG_USEC/WATCHDOG_PID
  // (the watchdog is enabled only if it is meant for this process).
  static Notifier FromEnvironment();

  bool enabled() const { return enabled_; }  // NOTIFY_SOCKET was set
  // systemd's watchdog timeout, if the watchdog is on for this process.
  std::optional<std::chrono::microseconds> watchdog_timeout() const { return watchdog_timeout_; }
  // How often KickWatchdogIfDue sends: half the timeout (systemd's advice), so
  // one late loop iteration does not cost a restart.
  std::optional<std::chrono::microseconds> watchdog_interval() const;

  // READY=1 is sent once per process (the queue daemon is ready before its
  // first run, and each run reports "connected"): later calls send only the
  // status line.
  Status NotifyReady(const std::string& status_line = "");
  Status SetStatus(const std::string& status_line);  // newlines become spaces
  // Appended to every later status line, e.g. "(queue: item 7, run 2 of 3,
  // 1 pending)": where the run in progress stands in the daemon's queue.
  void SetStatusContext(std::string context) { status_context_ = std::move(context); }
  Status KickWatchdog();
  // Sends WATCHDOG=1 if the watchdog is on and half the timeout has passed since
  // the last ping; true if it sent one. Call this from every loop iteration.
  Result<bool> KickWatchdogIfDue(Clock::time_point now = Clock::now());
  Status NotifyStopping(const std::string& status_line = "");

  uint64_t messages_sent() const { return messages_sent_; }

 private:
  Status Send(const std::string& message);
  bool enabled_ = false;
  std::optional<std::chrono::microseconds> watchdog_timeout_;
  std::optional<Clock::time_point> last_watchdog_;
  uint64_t messages_sent_ = 0;
  bool ready_sent_ = false;
  std::string status_context_;
};

}  // namespace standcal::control
