#pragma once
// Fault injection against the real `standcal run` (docs/reliability.md): the
// configurations, the injections (simulator fault knobs scheduled at chosen
// sim times, signals, a small tmpfs, store files damaged at start) and the
// judgement of one run: recovered, stopped safely, or neither, and whether any
// data was lost. Used by tests/e2e/fault_campaign.cpp (the campaign behind the
// table in docs/reliability.md) and tests/e2e/faults_test.cpp (its wire subset; the policies are tested in-process by
// runloop_*_test.cpp).
#include <sys/mount.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstring>
#include <map>
#include <optional>
#include <random>
#include <regex>
#include <set>
#include <sstream>

#include "e2e_util.hpp"
#include "fault_config.hpp"
#include "standcal/store/run_store.hpp"

namespace fi {

namespace fs = std::filesystem;
using standcal::store::RunState;
using standcal::store::RunStore;

// config/demo.yaml made short (ShortRunConfig) at time scale 200 — about 6 s
// of wall time and ~1200 s of sim time per run.
inline constexpr double kRunSimSeconds = 950;  // injections are scheduled in [5, this] (runs last ~1200 s)

inline YAML::Node BaseConfig() {
  YAML::Node c = ShortRunConfig();
  c["run"]["remeasure_failed_at_end"] = true;  // a transient fault has passed by the end
  c["hardware"]["simulator"]["time_scale"] = 200;
  c["store"]["plan_cache_dir"] = e2e::SharedPlanCache();
  return c;
}

inline fs::path Write(const YAML::Node& c, const fs::path& file) {
  YAML::Emitter out;
  out << c;
  std::ofstream(file) << out.c_str() << "\n";
  return file;
}

// ---- judging a run -------------------------------------------------------

struct Verdict {
  int exit_code = -1;
  fs::path run_dir;
  bool store_opened = false;
  bool integrity_ok = false;
  std::string integrity_error;
  size_t reported_stored = 0;  // "[ i/N] … attempt k …" lines: printed only after StorePosition succeeded
  size_t missing = 0;          // of those, not in the store
  std::string state;           // of the store
  std::string reason;
  bool axes_stopped = false;  // the run logged that it stopped the axes
  bool completed_in_bounds = false;
  int estimates = 0, inside = 0;
  int injections_fired = 0;  // "standsim: … injecting" lines
  bool recovered() const { return exit_code == 0 && completed_in_bounds && integrity_ok && missing == 0; }
  bool stopped_safely() const {
    return exit_code > 0 && exit_code < 128 && (state == "failed" || state == "aborted") && !reason.empty() &&
           axes_stopped && integrity_ok && missing == 0;
  }
  bool data_lost() const { return !integrity_ok || missing > 0; }
  std::string Brief() const {
    std::ostringstream s;
    s << "exit " << exit_code << ", state " << (state.empty() ? "-" : state) << ", integrity "
      << (integrity_ok ? "ok" : "FAILED " + integrity_error) << ", stored " << reported_stored << " (missing "
      << missing << "), estimates " << inside << "/" << estimates << " inside"
      << (reason.empty() ? "" : ", reason: " + reason);
    return s.str();
  }
};

// (index, attempt) of every position a run's output reported stored.
inline std::set<std::pair<int, int>> ReportedStored(const std::string& log) {
  static const std::regex re(R"(\[\s*([0-9]+)/[0-9]+\] alpha .* attempt ([0-9]+)  )");
  std::set<std::pair<int, int>> out;
  std::istringstream in(log);
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_search(line, m, re)) out.insert({std::stoi(m[1]) - 1, std::stoi(m[2])});
  }
  return out;
}

inline int CountOf(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

// The run directory created last (run ids start with the UTC time).
inline fs::path NewestRunDir(const fs::path& data_dir) {
  fs::path newest;
  std::error_code ec;
  if (!fs::is_directory(data_dir, ec)) return {};
  for (const auto& e : fs::directory_iterator(data_dir))
    if (e.is_directory() && fs::exists(e.path() / "run.sqlite") &&
        (newest.empty() || e.path().filename() > newest.filename()))
      newest = e.path();
  return newest;
}

// The run directories under data_dir.
inline std::set<fs::path> RunDirs(const fs::path& data_dir) {
  std::set<fs::path> dirs;
  std::error_code ec;
  if (!fs::is_directory(data_dir, ec)) return dirs;
  for (const auto& e : fs::directory_iterator(data_dir))
    if (e.is_directory() && fs::exists(e.path() / "run.sqlite")) dirs.insert(e.path());
  return dirs;
}
// The run directory that is not in `before` (a new run), else the only one.
inline fs::path NewRunDir(const fs::path& data_dir, const std::set<fs::path>& before) {
  const auto now = RunDirs(data_dir);
  for (const auto& d : now)
    if (!before.count(d)) return d;
  return now.size() == 1 ? *now.begin() : fs::path();
}

// Judges the run in `run_dir` after `logs` (all processes that worked on it).
inline Verdict JudgeRun(const fs::path& run_dir, int exit_code, const std::vector<std::string>& logs);
inline Verdict Judge(const fs::path& data_dir, int exit_code, const std::vector<std::string>& logs) {
  return JudgeRun(e2e::RunDir(data_dir), exit_code, logs);
}
inline Verdict JudgeRun(const fs::path& run_dir, int exit_code, const std::vector<std::string>& logs) {
  Verdict v;
  v.exit_code = exit_code;
  std::set<std::pair<int, int>> reported;
  for (const auto& log : logs) {
    auto r = ReportedStored(log);
    reported.insert(r.begin(), r.end());
    // Knob writes that switch a fault on (not the stall's axis selection).
    v.injections_fired += CountOf(log, "standsim: injecting") - CountOf(log, "standsim: injecting stall_axis");
  }
  v.reported_stored = reported.size();
  v.run_dir = run_dir;
  if (v.run_dir.empty()) {
    v.missing = reported.size();
    v.integrity_ok = reported.empty();
    v.integrity_error = "no run directory";
    return v;
  }
  auto store = RunStore::Open(v.run_dir.string(), RunStore::Mode::kReadOnly);
  if (!store.ok()) {
    v.integrity_error = store.error().message;
    v.missing = reported.size();
    return v;
  }
  v.store_opened = true;
  auto integrity = store->IntegrityCheck();
  v.integrity_ok = integrity.ok();
  if (!integrity.ok()) v.integrity_error = integrity.error().message;
  auto measured = store->MeasuredPositions();
  std::set<std::pair<int, int>> have;
  if (measured.ok())
    for (const auto& m : measured.value()) have.insert({m.index, m.attempt});
  for (const auto& r : reported) v.missing += have.count(r) ? 0 : 1;
  if (auto m = store->Metadata(); m.ok()) {
    v.state = standcal::store::ToString(m->state);
    v.reason = m->failure_reason;
  }
  if (auto ev = store->Events(); ev.ok())
    for (const auto& e : ev.value()) v.axes_stopped |= e.text.rfind("axes stopped", 0) == 0;
  if (v.state == "completed" && fs::exists(v.run_dir / "report.yaml")) {
    try {
      const YAML::Node report = YAML::LoadFile((v.run_dir / "report.yaml").string());
      for (const auto& p : report["parameters"]) {
        ++v.estimates;
        if (p["truth"] && p["guaranteed_error"] &&
            std::abs(p["estimate"].as<double>() - p["truth"].as<double>()) <= p["guaranteed_error"].as<double>())
          ++v.inside;
      }
    } catch (const std::exception&) {
    }
    v.completed_in_bounds = v.estimates == 18 && v.inside == 18;
  }
  return v;
}

// ---- running -------------------------------------------------------------

inline int RunStandcal(const fs::path& config, const fs::path& data, const fs::path& log, double timeout_s = 240) {
  const pid_t pid = e2e::Spawn({"run", "--config", config.string(), "--data-dir", data.string()}, log);
  return e2e::WaitExit(pid, timeout_s);
}

// A small tmpfs of its own at `dir` (root only). Returns "" or why not.
inline std::string MountTmpfs(const fs::path& dir, size_t bytes) {
  fs::create_directories(dir);
  const std::string opts = "size=" + std::to_string(bytes) + ",mode=0755";
  if (::mount("standcal-fault", dir.c_str(), "tmpfs", 0, opts.c_str()) != 0)
    return std::string("mount tmpfs: ") + std::strerror(errno);
  return "";
}
inline std::string Remount(const fs::path& dir, bool read_only) {
  if (::mount("standcal-fault", dir.c_str(), "tmpfs", MS_REMOUNT | (read_only ? MS_RDONLY : 0), nullptr) != 0)
    return std::string("remount: ") + std::strerror(errno);
  return "";
}
inline void Unmount(const fs::path& dir) { ::umount2(dir.c_str(), MNT_DETACH); }
// `dir` made read-only in place (a read-only bind mount over itself).
inline std::string BindReadOnly(const fs::path& dir) {
  if (::mount(dir.c_str(), dir.c_str(), nullptr, MS_BIND, nullptr) != 0)
    return std::string("bind mount: ") + std::strerror(errno);
  if (::mount(nullptr, dir.c_str(), nullptr, MS_REMOUNT | MS_BIND | MS_RDONLY, nullptr) != 0) {
    ::umount2(dir.c_str(), MNT_DETACH);
    return std::string("read-only remount: ") + std::strerror(errno);
  }
  return "";
}

// Fills the file system of `dir` until at most `leave` bytes are free.
inline void FillUntilFree(const fs::path& dir, uintmax_t leave) {
  std::error_code ec;
  const auto space = fs::space(dir, ec);
  if (ec || space.available <= leave) return;
  std::ofstream out(dir / "filler", std::ios::binary);
  std::vector<char> block(4096, 'x');
  for (uintmax_t n = space.available - leave; n >= block.size(); n -= block.size())
    out.write(block.data(), long(block.size()));
}

inline std::string Sha(const fs::path& p) {
  // Cheap content fingerprint (not cryptographic): size + FNV-1a.
  std::ifstream in(p, std::ios::binary);
  uint64_t h = 1469598103934665603ull, n = 0;
  char c;
  while (in.get(c)) {
    h = (h ^ uint8_t(c)) * 1099511628211ull;
    ++n;
  }
  return std::to_string(n) + ":" + std::to_string(h);
}

}  // namespace fi
