#include "standcal/control/notifier.hpp"

#include <systemd/sd-daemon.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>

namespace standcal::control {

namespace {
std::string OneLine(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::replace(s.begin(), s.end(), '\r', ' ');
  return s;
}
}  // namespace

Notifier Notifier::FromEnvironment() {
  Notifier n;
  const char* socket = std::getenv("NOTIFY_SOCKET");
  n.enabled_ = socket != nullptr && socket[0] != '\0';
  uint64_t usec = 0;
  // 0 = unset or meant for another PID (e.g. inherited by a child), <0 = malformed.
  if (n.enabled_ && sd_watchdog_enabled(0, &usec) > 0 && usec > 0)
    n.watchdog_timeout_ = std::chrono::microseconds(usec);
  return n;
}

std::optional<std::chrono::microseconds> Notifier::watchdog_interval() const {
  if (!watchdog_timeout_) return std::nullopt;
  return *watchdog_timeout_ / 2;
}

Status Notifier::Send(const std::string& message) {
  if (!enabled_) return OkStatus();
  const int rc = sd_notify(0, message.c_str());
  if (rc < 0)
    return MakeError(Error::Code::kIo,
                     "sd_notify(" + message.substr(0, message.find('\n')) + "): " + std::strerror(-rc));
  if (rc > 0) ++messages_sent_;
  return OkStatus();
}

Status Notifier::NotifyReady(const std::string& status_line) {
  if (ready_sent_) return status_line.empty() ? OkStatus() : SetStatus(status_line);
  std::string m = "READY=1";
  if (!status_line.empty())
    m += "\nSTATUS=" + OneLine(status_line + (status_context_.empty() ? "" : " " + status_context_));
  Status s = Send(m);
  if (s) ready_sent_ = true;
  return s;
}

Status Notifier::SetStatus(const std::string& status_line) {
  return Send("STATUS=" + OneLine(status_line + (status_context_.empty() ? "" : " " + status_context_)));
}

Status Notifier::KickWatchdog() {
  Status s = Send("WATCHDOG=1");
  if (s) last_watchdog_ = Clock::now();
  return s;
}

Result<bool> Notifier::KickWatchdogIfDue(Clock::time_point now) {
  if (!enabled_ || !watchdog_timeout_) return false;
  if (last_watchdog_ && now - *last_watchdog_ < *watchdog_interval()) return false;
  Status s = Send("WATCHDOG=1");
  if (!s) return s.error();
  last_watchdog_ = now;
  return true;
}

Status Notifier::NotifyStopping(const std::string& status_line) {
  std::string m = "STOPPING=1";
  if (!status_line.empty()) m += "\nSTATUS=" + OneLine(status_line);
  return Send(m);
}

}  // namespace standcal::control
