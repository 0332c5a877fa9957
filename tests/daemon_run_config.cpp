// The run's configuration: hardware.backend and run.plan_file (daemon_config.hpp).
#include <catch2/catch.hpp>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "daemon_test_util.hpp"
#include "standcal/daemon/daemon_config.hpp"

using namespace standcal;
using namespace standcal::daemon;
using Catch::Contains;
using standcal::daemon::testing::TempDir;

namespace {
const char* kBase =
    "grid: {alpha: [0, 360, 20], beta: [0, 360, 20]}\n"
    "sigma: 2.0e-5\n"
    "run: {g_model: 9.81}\n";
}  // namespace

TEST_CASE("hardware.backend: fake is a simulated backend with its own stand name, the devices need no section", "[daemon][config]") {
  const DaemonConfig c = ParseDaemonConfig(std::string(kBase) + "hardware: {backend: fake}\n", "t.yaml");
  CHECK(c.hardware.backend == Backend::kFake);
  CHECK(c.hardware.Simulated());
  CHECK(StandName(c.hardware, "bench 3") == "in-process fake stand (simulated)");
  CHECK(c.block.sample_rate_hz == c.hardware.simulator.block.sample_rate_hz);
  const DaemonConfig real = ParseDaemonConfig(std::string(kBase) +
                                                  "hardware: {backend: real}\nturntable: {tcp: {host: 10.0.0.2}}\n"
                                                  "block: {serial: {device: /dev/ttyUSB0}}\n",
                                              "t.yaml");
  CHECK_FALSE(real.hardware.Simulated());
  CHECK(StandName(real.hardware, "bench 3") == "bench 3");
  CHECK(ToString(Backend::kSimulated) == std::string("simulated"));
}

TEST_CASE("run.plan_file: relative to the configuration file, read at load, a missing one is a configuration error", "[daemon][config]") {
  TempDir dir;
  std::filesystem::create_directories(dir / "sub");
  const DaemonConfig base = ParseDaemonConfig(std::string(kBase) + "hardware: {backend: fake}\n", "t.yaml");
  const estimator::Plan plan = estimator::ComputePlan(base.plan);
  REQUIRE(plan.summary.ok);
  std::ofstream(dir / "sub/plan.yaml") << estimator::PlanToYaml(plan);
  std::ofstream(dir / "sub/config.yaml")
      << "grid: {alpha: [0, 360, 20], beta: [0, 360, 20]}\nsigma: 2.0e-5\nrun: {g_model: 9.81, plan_file: plan.yaml}\n"
         "hardware: {backend: fake}\n";
  // From another working directory.
  const auto cwd = std::filesystem::current_path();
  std::filesystem::current_path("/");
  const DaemonConfig c = LoadDaemonConfig(dir / "sub/config.yaml");
  std::filesystem::current_path(cwd);
  CHECK(c.run.plan_file == dir / "sub/plan.yaml");
  REQUIRE(c.plan_from_file);
  CHECK(c.plan_from_file->positions.size() == plan.positions.size());

  std::ofstream(dir / "sub/missing.yaml")
      << "grid: {alpha: [0, 360, 20], beta: [0, 360, 20]}\nsigma: 2.0e-5\nrun: {g_model: 9.81, plan_file: nope.yaml}\n"
         "hardware: {backend: fake}\n";
  try {
    (void)LoadDaemonConfig(dir / "sub/missing.yaml");
    FAIL("a missing plan file was accepted");
  } catch (const config::ConfigError& e) {
    CHECK(e.key() == "run.plan_file");
    CHECK_THAT(std::string(e.what()), Contains(dir / "sub/nope.yaml") && Contains("relative to the configuration file"));
  }
}
