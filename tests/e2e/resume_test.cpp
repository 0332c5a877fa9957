// SIGKILL at several moments, restart, continue (docs/daemon.md §6, "Resume"), with
// the real binaries: the simulator child dies with its parent every time. The
// same policy at every step of a run is tested in-process (runloop_crash_test.cpp).
#include <catch2/catch.hpp>

#include <regex>

#include "e2e_util.hpp"
#include "standcal/store/run_store.hpp"

using namespace e2e;
using standcal::store::MeasuredPosition;
using standcal::store::RunStore;

namespace {

size_t StoredCount(const fs::path& data) {
  const fs::path run = RunDir(data);
  if (run.empty()) return 0;
  auto store = RunStore::Open(run.string(), RunStore::Mode::kReadOnly);
  if (!store.ok()) return 0;
  auto m = store->MeasuredPositions();
  return m.ok() ? m->size() : 0;
}

std::vector<MeasuredPosition> Stored(const fs::path& data) {
  auto store = RunStore::Open(RunDir(data).string(), RunStore::Mode::kReadOnly);
  REQUIRE(store.ok());
  REQUIRE(store->IntegrityCheck().ok());
  return store->MeasuredPositions().value();
}

// The simulator pids the runs logged ("simulator pid N").
std::vector<pid_t> SimulatorPids(const fs::path& data) {
  auto store = RunStore::Open(RunDir(data).string(), RunStore::Mode::kReadOnly);
  std::vector<pid_t> pids;
  if (!store.ok()) return pids;
  const std::regex re("simulator pid ([0-9]+)");
  for (const auto& e : store->Events().value()) {
    std::smatch m;
    if (std::regex_search(e.text, m, re)) pids.push_back(std::stoi(m[1]));
  }
  return pids;
}

}  // namespace

TEST_CASE("SIGKILL at several points: the restarted run continues and its report is complete", "[e2e]") {
  const fs::path dir = TempDir("resume");
  const fs::path config = WriteConfig(dir);
  const fs::path data = dir / "data";
  std::vector<MeasuredPosition> before_kill;
  for (size_t kill_after : {3u, 9u, 17u}) {  // of the joint plan's 22 positions
    const pid_t pid = Spawn({"run", "--config", config.string(), "--data-dir", data.string()},
                            dir / ("log" + std::to_string(kill_after)));
    if (!WaitFor([&] { return StoredCount(data) >= kill_after; }, 120))
      FAIL("fewer than " << kill_after << " positions stored after 120 s; the run's output:\n"
                         << ReadFile(dir / ("log" + std::to_string(kill_after))));
    kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
    // The simulator child never outlives its parent.
    for (pid_t sim : SimulatorPids(data)) CHECK(WaitFor([&] { return !ProcessAlive(sim); }, 10));
    const auto stored = Stored(data);
    // What was stored before an earlier kill is unchanged.
    REQUIRE(stored.size() >= before_kill.size());
    for (const auto& old : before_kill) {
      auto now = std::find_if(stored.begin(), stored.end(), [&](const MeasuredPosition& m) {
        return m.index == old.index && m.attempt == old.attempt;
      });
      REQUIRE(now != stored.end());
      for (int k = 0; k < 3; ++k) CHECK(now->accel[k].kept.mean == old.accel[k].kept.mean);
      CHECK(now->finished_utc == old.finished_utc);
    }
    before_kill = stored;
  }
  const pid_t pid = Spawn({"run", "--config", config.string(), "--data-dir", data.string()}, dir / "log-final");
  const int code = WaitExit(pid, 300);
  INFO(ReadFile(dir / "log-final"));
  REQUIRE(code == 0);
  const fs::path run = RunDir(data);
  // One run directory only: the restarts continued the same run.
  int runs = 0;
  for (const auto& e : fs::directory_iterator(data)) runs += e.is_directory();
  CHECK(runs == 1);
  auto store = RunStore::Open(run.string(), RunStore::Mode::kReadOnly);
  const auto plan = store->Plan().value();
  const auto completed = store->CompletedPositions().value();
  CHECK(completed.size() == plan.size());
  // Every planned position exactly once in the report.
  const std::string csv = ReadFile(run / "positions.csv");
  CHECK(int(std::count(csv.begin(), csv.end(), '\n')) - 1 == int(plan.size()));
  const YAML::Node report = YAML::LoadFile((run / "report.yaml").string());
  REQUIRE(report["parameters"].size() == 18);
  for (const auto& p : report["parameters"]) {
    INFO(p["name"].as<std::string>());
    CHECK(std::abs(p["estimate"].as<double>() - p["truth"].as<double>()) <= p["guaranteed_error"].as<double>());
  }
  fs::remove_all(dir);
}
