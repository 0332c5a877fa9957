#pragma once
// The one launcher of standsim as a child process, used by the daemon
// (hardware.backend: simulated) and by the tests. It reads the endpoint
// lines the child prints before serving (Endpoints::Parse), then keeps
// draining its stdout so the child never blocks on a full pipe. The child
// never outlives this process: it gets PR_SET_PDEATHSIG (SIGKILL) before
// exec, so even a SIGKILLed parent leaves no simulator behind.
#include <sys/types.h>

#include <string>
#include <thread>
#include <vector>

#include "standcal/common/result.hpp"
#include "standcal/sim/endpoints.hpp"

namespace standcal::sim {

class StandsimProcess {
 public:
  StandsimProcess() = default;
  ~StandsimProcess();  // Stop()
  StandsimProcess(const StandsimProcess&) = delete;
  StandsimProcess& operator=(const StandsimProcess&) = delete;

  // Starts `program args...` and waits up to `startup_timeout_s` for both
  // endpoint lines. An error names the program and what went wrong (it
  // exited before serving, with its status; no endpoints in time).
  Status Start(const std::string& program, const std::vector<std::string>& args, double startup_timeout_s = 20.0);
  // Sends `signal`, waits (bounded, then SIGKILL) and returns the child's exit
  // status (-1 if it died of a signal or was not running). Idempotent.
  int Stop(int signal = 15 /* SIGTERM */);

  const Endpoints& endpoints() const { return endpoints_; }
  // Every line the child printed before serving (the endpoint lines).
  const std::vector<std::string>& lines() const { return lines_; }
  pid_t pid() const { return pid_; }
  bool running() const { return pid_ > 0; }

 private:
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  int exit_status_ = -1;
  std::thread drain_;
  Endpoints endpoints_;
  std::vector<std::string> lines_;
};

// standsim next to the running executable (build/bin or /usr/bin), else "standsim" on PATH.
std::string DefaultStandsimPath();

}  // namespace standcal::sim
