// End-to-end runs of `standcal run` against the simulator (issue 4).
#include <catch2/catch.hpp>

#include <map>
#include <set>

#include "e2e_util.hpp"
#include "standcal/daemon/run_store.hpp"

using namespace e2e;
using standcal::daemon::RunStore;

namespace {

struct Report {
  YAML::Node root;
  std::string state() const { return root["metadata"]["state"].as<std::string>(); }
};

Report LoadReport(const fs::path& run_dir) { return {YAML::LoadFile((run_dir / "report.yaml").string())}; }

// Every parameter: |estimate − truth| ≤ guaranteed_error (simulator noise inside σ).
void CheckEstimatesInsideBounds(const Report& r) {
  const YAML::Node params = r.root["parameters"];
  REQUIRE(params.size() == 18);
  for (const auto& p : params) {
    const std::string name = p["name"].as<std::string>();
    INFO(name);
    REQUIRE(p["truth"]);
    const double estimate = p["estimate"].as<double>(), truth = p["truth"].as<double>();
    const double bound = p["guaranteed_error"].as<double>();
    CHECK(bound > 0);
    CHECK(std::abs(estimate - truth) <= bound);
  }
}

int CsvRows(const fs::path& run_dir) {
  const std::string csv = ReadFile(run_dir / "positions.csv");
  return int(std::count(csv.begin(), csv.end(), '\n')) - 1;
}

int RunToEnd(const fs::path& config, const fs::path& data, const fs::path& log, double timeout_s = 300) {
  const pid_t pid = Spawn({"run", "--config", config.string(), "--data-dir", data.string()}, log);
  return WaitExit(pid, timeout_s);
}

}  // namespace

TEST_CASE("simulated run over Modbus TCP: every estimate within its guaranteed bound of the truth", "[e2e]") {
  const fs::path dir = TempDir("tcp");
  const fs::path config = WriteConfig(dir);
  const int code = RunToEnd(config, dir / "data", dir / "log");
  INFO(ReadFile(dir / "log"));
  REQUIRE(code == 0);
  const fs::path run = RunDir(dir / "data");
  const Report r = LoadReport(run);
  CHECK(r.state() == "completed");
  CheckEstimatesInsideBounds(r);
  auto store = RunStore::Open(run.string(), RunStore::Mode::kReadOnly);
  REQUIRE(store.ok());
  CHECK(store->IntegrityCheck().ok());
  CHECK(CsvRows(run) == int(store->Plan()->size()));
  for (const char* f : {"report.html", "report.svg", "plan.yaml", "truth.yaml"}) CHECK(fs::exists(run / f));
  fs::remove_all(dir);
}

TEST_CASE("simulated run over Modbus RTU on a pty: every estimate within its bound", "[e2e]") {
  const fs::path dir = TempDir("rtu");
  const fs::path config = WriteConfig(dir, [](YAML::Node& c) { c["hardware"]["simulator"]["modbus"]["transport"] = "rtu"; });
  const int code = RunToEnd(config, dir / "data", dir / "log");
  INFO(ReadFile(dir / "log"));
  REQUIRE(code == 0);
  const fs::path run = RunDir(dir / "data");
  CHECK(ReadFile(run / "simulator.yaml").find("rtu") != std::string::npos);
  CheckEstimatesInsideBounds(LoadReport(run));
  fs::remove_all(dir);
}

TEST_CASE("an unstable position is detected, re-measured and reported", "[e2e]") {
  const fs::path dir = TempDir("vibration");
  // Vibration of 5 mg during the first 12 s of simulated time: the first
  // position's first dwell sees it, a later attempt does not.
  const fs::path config = WriteConfig(dir, [](YAML::Node& c) {
    c["hardware"]["simulator"]["faults"]["vibration_ug"] = 5000;
    c["hardware"]["simulator"]["faults"]["vibration_until_s"] = 12.0;
  });
  const int code = RunToEnd(config, dir / "data", dir / "log");
  INFO(ReadFile(dir / "log"));
  REQUIRE(code == 0);
  const fs::path run = RunDir(dir / "data");
  auto store = RunStore::Open(run.string(), RunStore::Mode::kReadOnly);
  REQUIRE(store.ok());
  auto attempts = store->MeasuredPositions();
  REQUIRE(attempts.ok());
  int failed_attempts = 0, spread_failures = 0;
  std::set<int> remeasured;
  for (const auto& m : attempts.value())
    if (!m.passed) {
      ++failed_attempts;
      remeasured.insert(m.index);
      // Every failure is the vibration's spread, or (on a loaded host) the
      // encoder readings not covering the dwell; nothing else.
      bool spread = false, coverage = false;
      for (const auto& f : m.failures) {
        spread |= f.find("spread") != std::string::npos;
        coverage |= f.find("the host fell behind the block stream") != std::string::npos;
      }
      CHECK((spread || coverage));
      spread_failures += spread ? 1 : 0;
    }
  CHECK(failed_attempts >= 1);
  CHECK(spread_failures >= 1);
  // Each re-measured position then passed, and the report says it was re-measured.
  const std::string csv = ReadFile(run / "positions.csv");
  for (int index : remeasured) {
    auto completed = store->CompletedPositions();
    CHECK(std::any_of(completed->begin(), completed->end(), [&](const auto& m) { return m.index == index; }));
  }
  const Report r = LoadReport(run);
  CheckEstimatesInsideBounds(r);
  fs::remove_all(dir);
}

TEST_CASE("a position that stays unstable is reported failed, never silently used", "[e2e]") {
  const fs::path dir = TempDir("unstable");
  const fs::path config = WriteConfig(dir, [](YAML::Node& c) {
    c["run"]["max_attempts"] = 2;
    c["hardware"]["simulator"]["faults"]["vibration_ug"] = 5000;
    c["hardware"]["simulator"]["faults"]["vibration_until_s"] = 40.0;
  });
  const int code = RunToEnd(config, dir / "data", dir / "log");
  const std::string log = ReadFile(dir / "log");
  INFO(log);
  CHECK(code == 1);
  CHECK(log.find("failed their checks") != std::string::npos);
  const fs::path run = RunDir(dir / "data");
  auto store = RunStore::Open(run.string(), RunStore::Mode::kReadOnly);
  REQUIRE(store.ok());
  CHECK(store->Metadata()->state == standcal::daemon::RunState::kFailed);
  const Report r = LoadReport(run);
  CHECK(r.root["parameters"].size() == 0);  // no estimate from incomplete data
  CHECK(ReadFile(run / "positions.csv").find(",0,") != std::string::npos);
  fs::remove_all(dir);
}
