#pragma once
// Helpers for end-to-end tests: temporary run directories, configs derived
// from config/demo.yaml, spawning `standcal`, waiting with deadlines.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace e2e {

namespace fs = std::filesystem;

inline fs::path TempDir(const std::string& name) {
  std::random_device rd;
  const fs::path dir = fs::temp_directory_path() /
                       ("standcal-e2e-" + name + "-" + std::to_string(getpid()) + "-" + std::to_string(rd() % 100000));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// One joint-plan cache for every run of the suite (store.plan_cache_dir):
// the runs share a few plan-relevant configurations, so each joint plan is
// computed once per build directory and then only proved (plan_cache.hpp) —
// a proof takes a few hundredths of a second on these grids. A test about the
// computation itself points plan_cache_dir elsewhere.
inline std::string SharedPlanCache() { return STANDCAL_TEST_PLAN_CACHE; }

// config/demo.yaml on a coarser grid and shorter dwell, so a run takes seconds;
// `edit` changes anything else.
inline fs::path WriteConfig(const fs::path& dir, const std::function<void(YAML::Node&)>& edit = {}) {
  YAML::Node c = YAML::LoadFile(std::string(STANDCAL_SOURCE_DIR) + "/config/demo.yaml");
  c["grid"]["alpha"] = std::vector<double>{0, 360, 10};
  c["grid"]["beta"] = std::vector<double>{0, 360, 10};
  c["run"]["dwell_s"] = 6.0;
  c["hardware"]["simulator"]["time_scale"] = 100;
  c["store"]["plan_cache_dir"] = SharedPlanCache();
  if (edit) edit(c);
  YAML::Emitter out;
  out << c;
  const fs::path file = dir / "config.yaml";
  std::ofstream(file) << out.c_str() << "\n";
  return file;
}

// Starts `standcal args...` with stdout+stderr to `log`; the child dies with the test.
inline pid_t Spawn(const std::vector<std::string>& args, const fs::path& log,
                   const std::vector<std::pair<std::string, std::string>>& env = {}, bool watchdog_pid = false) {
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    for (const auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
    if (watchdog_pid) setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    std::vector<char*> argv;
    std::string binary = STANDCAL_BINARY;
    argv.push_back(binary.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

// Exit code, or -1 if it did not exit within the timeout (then it is killed).
inline int WaitExit(pid_t pid, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // polling a child's exit, with a deadline
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  return -1;
}

// Polls `condition` until true or the deadline passes.
inline bool WaitFor(const std::function<bool()>& condition, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return condition();
}

inline std::string ReadFile(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

// The single run directory under data_dir.
inline fs::path RunDir(const fs::path& data_dir) {
  std::error_code ec;
  if (!fs::is_directory(data_dir, ec)) return {};
  for (const auto& e : fs::directory_iterator(data_dir))
    if (e.is_directory() && fs::exists(e.path() / "run.sqlite")) return e.path();
  return {};
}

inline bool ProcessAlive(pid_t pid) {
  return pid > 0 && kill(pid, 0) == 0 && fs::exists("/proc/" + std::to_string(pid)) &&
         ReadFile("/proc/" + std::to_string(pid) + "/stat").find(") Z") == std::string::npos;
}

}  // namespace e2e
