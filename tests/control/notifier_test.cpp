#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <cstdlib>
#include <cstring>
#include <string>

#include "daemon_test_util.hpp"
#include "standcal/control/notifier.hpp"

using namespace standcal;
using namespace standcal::control;
using standcal::daemon::testing::TempDir;

namespace {

// Plays systemd's side: a datagram socket at NOTIFY_SOCKET.
class FakeSystemd {
 public:
  explicit FakeSystemd(const std::string& path) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
    bound_ = bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
  }
  ~FakeSystemd() { close(fd_); }
  bool bound() const { return bound_; }
  // The next datagram, or "" if none arrives before the deadline.
  std::string Receive(int timeout_ms = 2000) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) return "";
    char buf[4096];
    ssize_t n = recv(fd_, buf, sizeof buf, 0);
    return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "";
  }

 private:
  int fd_ = -1;
  bool bound_ = false;
};

struct EnvGuard {
  ~EnvGuard() {
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_USEC");
    unsetenv("WATCHDOG_PID");
  }
};

}  // namespace

TEST_CASE("Notifier sends READY, STATUS, WATCHDOG and STOPPING to NOTIFY_SOCKET") {
  TempDir dir;
  EnvGuard env;
  const std::string path = dir / "notify.sock";
  FakeSystemd systemd(path);
  REQUIRE(systemd.bound());
  setenv("NOTIFY_SOCKET", path.c_str(), 1);
  setenv("WATCHDOG_USEC", "2000000", 1);
  setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);

  Notifier n = Notifier::FromEnvironment();
  REQUIRE(n.enabled());
  REQUIRE(n.watchdog_timeout().has_value());
  CHECK(n.watchdog_timeout()->count() == 2000000);
  CHECK(n.watchdog_interval()->count() == 1000000);

  REQUIRE(n.NotifyReady("run r1: 0 of 18").ok());
  CHECK(systemd.Receive() == "READY=1\nSTATUS=run r1: 0 of 18");
  REQUIRE(n.SetStatus("measuring 3 of 18\nsecond line").ok());
  CHECK(systemd.Receive() == "STATUS=measuring 3 of 18 second line");

  const auto t0 = Notifier::Clock::now();
  Result<bool> first = n.KickWatchdogIfDue(t0);
  REQUIRE(first.ok());
  CHECK(*first);
  CHECK(systemd.Receive() == "WATCHDOG=1");
  // Not due again until half the timeout has passed.
  CHECK_FALSE(*n.KickWatchdogIfDue(t0 + std::chrono::milliseconds(900)));
  CHECK(systemd.Receive(50) == "");
  CHECK(*n.KickWatchdogIfDue(t0 + std::chrono::milliseconds(1001)));
  CHECK(systemd.Receive() == "WATCHDOG=1");

  REQUIRE(n.KickWatchdog().ok());
  CHECK(systemd.Receive() == "WATCHDOG=1");
  REQUIRE(n.NotifyStopping("shutting down").ok());
  CHECK(systemd.Receive() == "STOPPING=1\nSTATUS=shutting down");
  CHECK(n.messages_sent() == 6);
}

TEST_CASE("Notifier: a watchdog meant for another process is ignored") {
  TempDir dir;
  EnvGuard env;
  const std::string path = dir / "notify.sock";
  FakeSystemd systemd(path);
  setenv("NOTIFY_SOCKET", path.c_str(), 1);
  setenv("WATCHDOG_USEC", "2000000", 1);
  setenv("WATCHDOG_PID", std::to_string(getpid() + 1).c_str(), 1);
  Notifier n = Notifier::FromEnvironment();
  CHECK(n.enabled());
  CHECK_FALSE(n.watchdog_timeout().has_value());
  CHECK_FALSE(*n.KickWatchdogIfDue());
  CHECK(systemd.Receive(50) == "");
}

TEST_CASE("Notifier is a silent no-op without NOTIFY_SOCKET") {
  EnvGuard env;
  unsetenv("NOTIFY_SOCKET");
  Notifier n = Notifier::FromEnvironment();
  CHECK_FALSE(n.enabled());
  CHECK(n.NotifyReady().ok());
  CHECK(n.SetStatus("x").ok());
  CHECK(n.KickWatchdog().ok());
  CHECK_FALSE(*n.KickWatchdogIfDue());
  CHECK(n.NotifyStopping().ok());
  CHECK(n.messages_sent() == 0);
}

TEST_CASE("Notifier: an unreachable NOTIFY_SOCKET is an error value, not a crash") {
  TempDir dir;
  EnvGuard env;
  setenv("NOTIFY_SOCKET", (dir / "nobody-listens.sock").c_str(), 1);
  Notifier n = Notifier::FromEnvironment();
  Status s = n.NotifyReady();
  CHECK_FALSE(s.ok());
  CHECK(s.error().message.find("sd_notify") != std::string::npos);
}

TEST_CASE("Notifier: READY=1 once per process, later runs' readiness is a status line with the queue's context") {
  TempDir dir;
  EnvGuard env;
  const std::string path = dir / "notify.sock";
  FakeSystemd systemd(path);
  REQUIRE(systemd.bound());
  setenv("NOTIFY_SOCKET", path.c_str(), 1);
  Notifier n = Notifier::FromEnvironment();
  REQUIRE(n.NotifyReady("idle, 0 pending").ok());
  CHECK(systemd.Receive() == "READY=1\nSTATUS=idle, 0 pending");
  n.SetStatusContext("(queue: item 3, run 2 of 5, 3 pending)");
  REQUIRE(n.NotifyReady("run r2: connected").ok());
  CHECK(systemd.Receive() == "STATUS=run r2: connected (queue: item 3, run 2 of 5, 3 pending)");
  REQUIRE(n.SetStatus("measuring: position 12 of 27").ok());
  CHECK(systemd.Receive() == "STATUS=measuring: position 12 of 27 (queue: item 3, run 2 of 5, 3 pending)");
  n.SetStatusContext("");
  REQUIRE(n.SetStatus("idle, 3 pending").ok());
  CHECK(systemd.Receive() == "STATUS=idle, 3 pending");
}
