// End-to-end runs of `standcal run` against the simulator over the wire
// (loopback Modbus TCP, Modbus RTU and the block on ptys).
#include <catch2/catch.hpp>

#include <map>
#include <set>

#include "e2e_util.hpp"
#include "standcal/store/run_store.hpp"

using namespace e2e;
using standcal::store::RunStore;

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
  const fs::path config =
      WriteConfig(dir, [](YAML::Node& c) { c["hardware"]["simulator"]["modbus"]["transport"] = "rtu"; });
  const int code = RunToEnd(config, dir / "data", dir / "log");
  INFO(ReadFile(dir / "log"));
  REQUIRE(code == 0);
  const fs::path run = RunDir(dir / "data");
  CHECK(ReadFile(run / "simulator.yaml").find("rtu") != std::string::npos);
  CheckEstimatesInsideBounds(LoadReport(run));
  fs::remove_all(dir);
}
