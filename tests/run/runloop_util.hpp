#pragma once
// Run-loop policy tests: whole runs of ExecuteRun in this process against the
// fake backend (hardware.backend: fake — the simulator's stand and block,
// exact model and fault knobs, on a virtual clock), so a calibration takes
// a fraction of a second and every run is deterministic. Faults are
// scripted with the simulator's faults.schedule (sim seconds = virtual
// seconds here) or by a hook on the virtual clock; operator commands and
// crashes by the step observer.
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "fault_config.hpp"
#include "standcal/hardware/hardware.hpp"
#include "standcal/run/run.hpp"
#include "standcal/sim/in_process_rig.hpp"

namespace runloop {

namespace fs = std::filesystem;
using namespace standcal;
using namespace standcal::settings;
using namespace standcal::store;
using namespace standcal::control;
using namespace standcal::run;
using namespace standcal::hardware;

// A directory on a tmpfs when there is one: the store fsyncs every position.
class TempDir {
 public:
  TempDir() {
    const fs::path base = fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    std::string t = (base / "standcal-runloop-XXXXXX").string();
    path_ = ::mkdtemp(t.data());
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// The fault campaign's short runs (52 positions, 4 s dwells, 1 s settle) on the fake backend.
inline YAML::Node BaseYaml() {
  YAML::Node c = fi::ShortRunConfig();
  c["hardware"]["backend"] = "fake";
  return c;
}
using fi::BlockSettleForWarmup;
using fi::Knob;
using fi::Schedule;

// The plan of the base grid, computed once per test process.
inline const estimator::Plan& BasePlan(const DaemonConfig& config) {
  static const estimator::Plan plan = estimator::ComputePlan(config.plan);
  return plan;
}

class Harness {
 public:
  YAML::Node yaml = BaseYaml();
  CommandQueue commands;
  StatusBoard status;
  std::atomic<bool> stop{false};
  // Called as each step starts (operator commands, crashes…).
  std::function<void(RunStep, int)> on_step;
  // Edits the parsed configuration (what YAML cannot say, e.g. a block
  // configured for another rate than the simulated one streams at).
  std::function<void(DaemonConfig&)> edit;
  // Called with the fake devices before the run connects (clock hooks, the rig).
  std::function<void(FakeHardware&)> on_hardware;
  FakeHardware parts;  // of the last run
  int runs = 0;

  fs::path data() const { return dir_.path() / "data"; }

  DaemonConfig Config() const {
    YAML::Emitter out;
    out << yaml;
    DaemonConfig c = ParseDaemonConfig(std::string(out.c_str()) + "\n", "runloop-test.yaml");
    if (c.plan.grid.alpha.step_deg == 20 && c.plan.grid.beta.step_deg == 20) c.plan_from_file = BasePlan(c);
    if (edit) edit(c);
    return c;
  }

  RunSummary Run() {
    const DaemonConfig config = Config();
    RunContext ctx;
    ctx.data_dir = data().string();
    fs::create_directories(data());
    ctx.foreground = true;
    ctx.stop_requested = &stop;
    ctx.commands = &commands;
    ctx.status = &status;
    ctx.on_step = on_step;
    ctx.make_hardware = [this](const DaemonConfig& c, const std::string& run_dir) {
      auto h = MakeFakeHardware(c, run_dir, nullptr, &parts);
      if (h.ok() && on_hardware) on_hardware(parts);
      return h;
    };
    ++runs;
    return ExecuteRun(config, ctx);
  }

  // Runs in a child process that the observer may end with Crash(): a
  // SIGKILL at that moment. Returns the child's exit status.
  int RunInChild() {
    std::fflush(stdout);
    const pid_t pid = fork();
    if (pid == 0) {
      const RunSummary s = Run();
      std::_Exit(s.completed ? 0 : 1);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  // In a child: dies at once, as a SIGKILL or a power cut would.
  [[noreturn]] static void Crash() { std::_Exit(99); }

  fs::path RunDir() const {
    std::error_code ec;
    if (!fs::is_directory(data(), ec)) return {};
    for (const auto& e : fs::directory_iterator(data()))
      if (e.is_directory() && fs::exists(e.path() / "run.sqlite")) return e.path();
    return {};
  }
  int RunDirs() const {
    int n = 0;
    for (const auto& e : fs::directory_iterator(data())) n += e.is_directory() && fs::exists(e.path() / "run.sqlite");
    return n;
  }
  RunStore Store() const {
    auto s = RunStore::Open(RunDir().string(), RunStore::Mode::kReadOnly);
    REQUIRE(s.ok());
    return std::move(s).value();
  }
  std::vector<MeasuredPosition> Attempts() const { return Store().MeasuredPositions().value(); }
  std::vector<std::string> Events() const {
    std::vector<std::string> out;
    for (const auto& e : Store().Events().value()) out.push_back(e.text);
    return out;
  }
  std::vector<std::string> EventsWith(const std::string& text) const {
    std::vector<std::string> out;
    for (const auto& e : Events())
      if (e.find(text) != std::string::npos) out.push_back(e);
    return out;
  }
  std::vector<std::string> FailuresWith(const std::string& text) const {
    std::vector<std::string> out;
    for (const auto& m : Attempts())
      for (const auto& f : m.failures)
        if (f.find(text) != std::string::npos) out.push_back(f);
    return out;
  }
  YAML::Node Report() const { return YAML::LoadFile((RunDir() / "report.yaml").string()); }

 private:
  TempDir dir_;
};

// Every parameter of report.yaml within its guaranteed bound of the truth.
inline int EstimatesInsideBounds(const YAML::Node& report) {
  int inside = 0;
  for (const auto& p : report["parameters"]) {
    INFO(p["name"].as<std::string>());
    REQUIRE(p["truth"]);
    const bool ok =
        std::abs(p["estimate"].as<double>() - p["truth"].as<double>()) <= p["guaranteed_error"].as<double>();
    CHECK(ok);
    inside += ok;
  }
  return inside;
}

inline bool Contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace runloop
