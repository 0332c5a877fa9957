#pragma once
// Test helpers for the drivers' integration tests (header-only, tests only):
// a child standsim process with its endpoints, and Result checks with the
// error text in the failure message. Nothing here fakes a protocol.
#include <catch2/catch.hpp>

#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <string>
#include <thread>

#include "standcal/common/result.hpp"
#include "standcal/drivers/register_map.hpp"
#include "standcal/drivers/turntable.hpp"
#include "standcal/drivers/turntable_options.hpp"
#include "standcal/sim/standsim_process.hpp"

namespace drivertest {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using standcal::Result;
using standcal::Status;

#ifdef STANDSIM_PATH
// standsim with a config, started by the project's one launcher
// (sim::StandsimProcess: endpoint lines, PR_SET_PDEATHSIG), stopped at teardown.
class SimProcess {
 public:
  explicit SimProcess(const std::string& yaml) {
    char path[] = "/tmp/standcal-drivers-sim-XXXXXX.yaml";
    const int cfd = ::mkstemps(path, 5);
    REQUIRE(cfd >= 0);
    config_path_ = path;
    REQUIRE(::write(cfd, yaml.data(), yaml.size()) == static_cast<ssize_t>(yaml.size()));
    ::close(cfd);
    const Status started = process_.Start(STANDSIM_PATH, {"--config", config_path_}, 15);
    INFO((started.ok() ? std::string() : started.error().message));
    REQUIRE(started.ok());
    const standcal::sim::Endpoints& e = process_.endpoints();
    tcp_host = e.host;
    tcp_port = e.tcp_port;
    rtu_device = e.rtu_path;
    block_device = e.block_path;
    if (e.command_tcp_port > 0) {
      command_host = e.command_host;
      command_port = e.command_tcp_port;
    }
    command_device = e.command_path;
  }
  ~SimProcess() { Kill(); }
  SimProcess(const SimProcess&) = delete;
  SimProcess& operator=(const SimProcess&) = delete;

  void Kill() {
    process_.Stop();
    if (!config_path_.empty()) ::unlink(config_path_.c_str());
    config_path_.clear();
  }

  std::string tcp_host;
  int tcp_port = 0;
  std::string rtu_device;
  std::string block_device;
  // With `command:` in the config: the command-set endpoint.
  std::string command_host;
  int command_port = 0;
  std::string command_device;

 private:
  standcal::sim::StandsimProcess process_;
  std::string config_path_;
};

#endif  // STANDSIM_PATH

inline void RequireOk(const Status& s) {
  INFO((s.ok() ? std::string() : std::string(standcal::ToString(s.error().code)) + ": " + s.error().message));
  REQUIRE(s.ok());
}

template <typename T>
void RequireOk(const Result<T>& r) {
  INFO((r.ok() ? std::string() : std::string(standcal::ToString(r.error().code)) + ": " + r.error().message));
  REQUIRE(r.ok());
}

// Polls `cond` until it holds or the deadline passes.
inline bool WaitFor(const std::function<bool()>& cond, std::chrono::milliseconds deadline = 5000ms) {
  const auto end = Clock::now() + deadline;
  while (Clock::now() < end) {
    if (cond()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return cond();
}

// A move that must succeed: reached within the deadband in at most
// retries + 1 attempts, the encoders read there afterwards, enabled, still.
// `reports_enabled`: the controller's status has an enabled flag (a command
// set without one is always enabled).
inline void MoveAndCheck(standcal::drivers::Turntable& tt, standcal::drivers::AnglePair target,
                         const standcal::drivers::TurntableOptions& o, bool reports_enabled = true) {
  using standcal::drivers::AngleErrorDeg;
  auto r = tt.MoveTo(target);
  INFO("move to " << target.alpha_deg << ", " << target.beta_deg);
  RequireOk(r);
  const double db = o.deadband_deg;
  CHECK(std::fabs(AngleErrorDeg(r->reached.angles.alpha_deg, target.alpha_deg)) <= db);
  CHECK(std::fabs(AngleErrorDeg(r->reached.angles.beta_deg, target.beta_deg)) <= db);
  CHECK(r->attempts >= 1);
  CHECK(r->attempts <= o.retries + 1);
  auto a = tt.ReadAngles();
  RequireOk(a);
  CHECK(std::fabs(AngleErrorDeg(a->angles.alpha_deg, target.alpha_deg)) <= 2 * db);
  CHECK(std::fabs(AngleErrorDeg(a->angles.beta_deg, target.beta_deg)) <= 2 * db);
  auto st = tt.ReadStatus();
  RequireOk(st);
  CHECK_FALSE(st->moving);
  if (reports_enabled) CHECK(st->enabled);
  CHECK_FALSE(st->fault);
}

}  // namespace drivertest
