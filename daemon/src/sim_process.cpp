#include "standcal/daemon/sim_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <sstream>

namespace standcal::daemon {

std::string DefaultStandsimPath() {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto candidate = self.parent_path() / "standsim";
    if (std::filesystem::exists(candidate)) return candidate.string();
  }
  return "standsim";
}

SimulatorProcess::~SimulatorProcess() { Stop(); }

Status SimulatorProcess::Start(const std::string& standsim_path, const std::string& config_file,
                               const std::string& truth_file, double startup_timeout_s) {
  int pipe_fds[2];
  if (pipe2(pipe_fds, O_CLOEXEC) != 0)
    return MakeError(Error::Code::kInternal, std::string("pipe: ") + std::strerror(errno));
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    close(pipe_fds[0]);
    close(pipe_fds[1]);
    return MakeError(Error::Code::kInternal, std::string("fork: ") + std::strerror(errno));
  }
  if (pid == 0) {
    // Child: die with the parent (also if it is SIGKILLed), stdout to the pipe.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    dup2(pipe_fds[1], STDOUT_FILENO);
    const char* argv[] = {standsim_path.c_str(), "--config", config_file.c_str(), "--truth-out",
                          truth_file.c_str(), "--die-with-parent", nullptr};
    execvp(argv[0], const_cast<char* const*>(argv));
    std::fprintf(stderr, "cannot start %s: %s\n", standsim_path.c_str(), std::strerror(errno));
    _exit(127);
  }
  close(pipe_fds[1]);
  pid_ = pid;
  stdout_fd_ = pipe_fds[0];

  // Read endpoint lines until both the Modbus and the block endpoint are known.
  std::string buffer;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(startup_timeout_s);
  bool have_modbus = false, have_block = false;
  while (!(have_modbus && have_block)) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      Stop();
      return MakeError(Error::Code::kTimeout, "the simulator (" + standsim_path + ") did not report its endpoints within " +
                                                  std::to_string(startup_timeout_s) + " s");
    }
    pollfd p{stdout_fd_, POLLIN, 0};
    if (poll(&p, 1, int(std::min<long>(left, 200))) <= 0) continue;
    char chunk[512];
    const ssize_t n = read(stdout_fd_, chunk, sizeof chunk);
    if (n <= 0) {
      int status = 0;
      waitpid(pid_, &status, 0);
      pid_ = -1;
      return MakeError(Error::Code::kIo, "the simulator (" + standsim_path + ") exited before serving (status " +
                                             std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                                             "); is its configuration valid?");
    }
    buffer.append(chunk, size_t(n));
    size_t nl;
    while ((nl = buffer.find('\n')) != std::string::npos) {
      std::istringstream line(buffer.substr(0, nl));
      buffer.erase(0, nl + 1);
      std::string kind, where;
      line >> kind >> where;
      if (kind == "modbus-tcp") {
        const auto colon = where.rfind(':');
        endpoints_.modbus_kind = kind;
        endpoints_.host = where.substr(0, colon);
        endpoints_.port = std::atoi(where.substr(colon + 1).c_str());
        have_modbus = endpoints_.port > 0;
      } else if (kind == "modbus-rtu") {
        endpoints_.modbus_kind = kind;
        endpoints_.rtu_device = where;
        have_modbus = !where.empty();
      } else if (kind == "block-serial") {
        endpoints_.block_device = where;
        have_block = !where.empty();
      }
    }
  }
  // Keep draining its stdout so the child never blocks on a full pipe.
  drain_ = std::thread([fd = stdout_fd_] {
    char sink[512];
    while (read(fd, sink, sizeof sink) > 0) {
    }
  });
  return OkStatus();
}

void SimulatorProcess::Stop() {
  if (pid_ > 0) {
    kill(pid_, SIGTERM);
    // Bounded wait, then SIGKILL: Stop() must not hang a failing run.
    for (int i = 0; i < 100; ++i) {
      int status;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        break;
      }
      usleep(20000);
    }
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }
  if (drain_.joinable()) drain_.join();  // the child's exit closes the pipe
  if (stdout_fd_ >= 0) {
    close(stdout_fd_);
    stdout_fd_ = -1;
  }
}

}  // namespace standcal::daemon
