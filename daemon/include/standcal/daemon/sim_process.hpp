#pragma once
// The simulator as a child process: `standsim --config F --truth-out T
// --die-with-parent`, its endpoints read from its first output lines. The
// child never outlives the parent: it gets PR_SET_PDEATHSIG (SIGKILL) before
// exec, so even a SIGKILLed `standcal run` leaves no simulator behind.
#include <sys/types.h>

#include <string>
#include <thread>

#include "standcal/drivers/result.hpp"

namespace standcal::daemon {

struct SimEndpoints {
  std::string modbus_kind;  // "modbus-tcp" | "modbus-rtu"
  std::string host;
  int port = 0;
  std::string rtu_device;
  std::string block_device;
};

class SimulatorProcess {
 public:
  SimulatorProcess() = default;
  ~SimulatorProcess();  // Stop()
  SimulatorProcess(const SimulatorProcess&) = delete;
  SimulatorProcess& operator=(const SimulatorProcess&) = delete;

  Status Start(const std::string& standsim_path, const std::string& config_file,
               const std::string& truth_file, double startup_timeout_s = 20.0);
  void Stop();
  const SimEndpoints& endpoints() const { return endpoints_; }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  std::thread drain_;
  SimEndpoints endpoints_;
};

// standsim next to the running executable (build/bin or /usr/bin), else "standsim" on PATH.
std::string DefaultStandsimPath();

}  // namespace standcal::daemon
