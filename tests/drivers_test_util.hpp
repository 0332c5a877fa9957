#pragma once
// Test helpers for the drivers' integration tests (header-only, tests only):
// a child standsim process with its endpoints, and Result checks with the
// error text in the failure message. Nothing here fakes a protocol.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <functional>
#include <string>
#include <thread>

#include "standcal/drivers/register_map.hpp"
#include "standcal/drivers/result.hpp"
#include "standcal/drivers/turntable.hpp"
#include "standcal/drivers/turntable_options.hpp"

namespace drivertest {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using standcal::Result;
using standcal::Status;

#ifdef STANDSIM_PATH
// Spawns standsim with a config, reads its endpoint lines, kills it at teardown.
// The child gets PR_SET_PDEATHSIG so it never outlives the test process.
class SimProcess {
 public:
  explicit SimProcess(const std::string& yaml) {
    char path[] = "/tmp/standcal-drivers-sim-XXXXXX.yaml";
    const int cfd = ::mkstemps(path, 5);
    REQUIRE(cfd >= 0);
    config_path_ = path;
    REQUIRE(::write(cfd, yaml.data(), yaml.size()) == static_cast<ssize_t>(yaml.size()));
    ::close(cfd);
    int out[2];
    REQUIRE(::pipe2(out, O_CLOEXEC) == 0);
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    REQUIRE(pid_ >= 0);
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(127);
      ::dup2(out[1], STDOUT_FILENO);
      const char* argv[] = {STANDSIM_PATH, "--config", config_path_.c_str(), nullptr};
      ::execv(STANDSIM_PATH, const_cast<char**>(argv));
      ::_exit(127);
    }
    ::close(out[1]);
    out_fd_ = out[0];
    ReadEndpoints();
  }
  ~SimProcess() { Kill(); }
  SimProcess(const SimProcess&) = delete;
  SimProcess& operator=(const SimProcess&) = delete;

  void Kill() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      const auto end = Clock::now() + 3s;
      int status = 0;
      while (::waitpid(pid_, &status, WNOHANG) == 0) {
        if (Clock::now() > end) {
          ::kill(pid_, SIGKILL);
          ::waitpid(pid_, &status, 0);
          break;
        }
        std::this_thread::sleep_for(5ms);  // reaping a child: there is no fd to wait on
      }
      pid_ = -1;
    }
    if (out_fd_ >= 0) ::close(out_fd_);
    out_fd_ = -1;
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
  void ReadEndpoints() {
    std::string text;
    const auto end = Clock::now() + 15s;
    auto complete = [&] {
      return text.find("block-serial ") != std::string::npos &&
             (text.find("modbus-tcp ") != std::string::npos || text.find("modbus-rtu ") != std::string::npos) &&
             text.back() == '\n' && std::count(text.begin(), text.end(), '\n') >= 2;
    };
    while (!(!text.empty() && complete())) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count();
      REQUIRE(left > 0);  // standsim did not print its endpoints in time
      pollfd p{out_fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left)) <= 0) continue;
      char buf[512];
      const ssize_t n = ::read(out_fd_, buf, sizeof buf);
      INFO("standsim output so far: " << text);
      REQUIRE(n > 0);  // standsim exited before printing endpoints (see its stderr)
      text.append(buf, static_cast<size_t>(n));
    }
    size_t pos = 0;
    while (pos < text.size()) {
      const size_t nl = text.find('\n', pos);
      const std::string line = text.substr(pos, nl - pos);
      pos = nl == std::string::npos ? text.size() : nl + 1;
      if (line.rfind("modbus-tcp ", 0) == 0) {
        const std::string hp = line.substr(11);
        const size_t colon = hp.rfind(':');
        tcp_host = hp.substr(0, colon);
        tcp_port = std::stoi(hp.substr(colon + 1));
      } else if (line.rfind("modbus-rtu ", 0) == 0) {
        rtu_device = line.substr(11);
      } else if (line.rfind("block-serial ", 0) == 0) {
        block_device = line.substr(13);
      } else if (line.rfind("command-tcp ", 0) == 0) {
        const std::string hp = line.substr(12);
        const size_t colon = hp.rfind(':');
        command_host = hp.substr(0, colon);
        command_port = std::stoi(hp.substr(colon + 1));
      } else if (line.rfind("command-serial ", 0) == 0) {
        command_device = line.substr(15);
      }
    }
    REQUIRE_FALSE(block_device.empty());
  }

  pid_t pid_ = -1;
  int out_fd_ = -1;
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
inline void MoveAndCheck(standcal::drivers::Turntable& tt, standcal::drivers::AnglePair target,
                         const standcal::drivers::TurntableOptions& o) {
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
  CHECK(st->enabled);
  CHECK_FALSE(st->fault);
}

}  // namespace drivertest
