#include "standcal/sim/standsim_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>

namespace standcal::sim {

std::string DefaultStandsimPath() {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto candidate = self.parent_path() / "standsim";
    if (std::filesystem::exists(candidate)) return candidate.string();
  }
  return "standsim";
}

StandsimProcess::~StandsimProcess() { Stop(); }

Status StandsimProcess::Start(const std::string& program, const std::vector<std::string>& args,
                              double startup_timeout_s) {
  if (pid_ > 0) return MakeError(Error::Code::kInternal, "standsim already started (pid " + std::to_string(pid_) + ")");
  int pipe_fds[2];
  if (pipe2(pipe_fds, O_CLOEXEC) != 0)
    return MakeError(Error::Code::kInternal, std::string("pipe: ") + std::strerror(errno));
  std::vector<std::string> argv_text{program};
  argv_text.insert(argv_text.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);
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
    execvp(argv[0], argv.data());
    std::fprintf(stderr, "cannot start %s: %s\n", program.c_str(), std::strerror(errno));
    _exit(127);
  }
  close(pipe_fds[1]);
  pid_ = pid;
  stdout_fd_ = pipe_fds[0];
  exit_status_ = -1;
  endpoints_ = Endpoints{};
  lines_.clear();

  std::string buffer;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(startup_timeout_s);
  while (!endpoints_.Complete()) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      Stop(SIGKILL);
      return MakeError(Error::Code::kTimeout, "the simulator (" + program + ") did not report its endpoints within " +
                                                  std::to_string(startup_timeout_s) + " s");
    }
    pollfd p{stdout_fd_, POLLIN, 0};
    if (poll(&p, 1, int(std::min<long>(left, 200))) <= 0) continue;
    char chunk[512];
    const ssize_t n = read(stdout_fd_, chunk, sizeof chunk);
    if (n <= 0) {
      const int status = Stop(SIGKILL);
      return MakeError(Error::Code::kIo, "the simulator (" + program + ") exited before serving (status " +
                                             std::to_string(status) + "); is its configuration valid?");
    }
    buffer.append(chunk, size_t(n));
    size_t nl;
    while ((nl = buffer.find('\n')) != std::string::npos) {
      const std::string line = buffer.substr(0, nl);
      buffer.erase(0, nl + 1);
      if (endpoints_.Parse(line)) lines_.push_back(line);
    }
  }
  drain_ = std::thread([fd = stdout_fd_] {
    char sink[512];
    while (read(fd, sink, sizeof sink) > 0) {
    }
  });
  return OkStatus();
}

int StandsimProcess::Stop(int signal) {
  if (pid_ > 0) {
    kill(pid_, signal);
    // Bounded wait, then SIGKILL: stopping must not hang a failing run.
    int status = 0;
    bool reaped = false;
    for (int i = 0; i < 150 && !reaped; ++i) {
      if (waitpid(pid_, &status, WNOHANG) == pid_)
        reaped = true;
      else
        usleep(20000);  // reaping a child: there is no descriptor to wait on
    }
    if (!reaped) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status, 0);
    }
    exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    pid_ = -1;
  }
  if (drain_.joinable()) drain_.join();  // the child's exit closes the pipe
  if (stdout_fd_ >= 0) {
    close(stdout_fd_);
    stdout_fd_ = -1;
  }
  return exit_status_;
}

}  // namespace standcal::sim
