// The run's configuration: hardware.backend and run.plan_file (daemon_config.hpp).
#include <unistd.h>
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "daemon_test_util.hpp"
#include "standcal/settings/daemon_config.hpp"

using namespace standcal;
using namespace standcal::settings;
using Catch::Contains;
using standcal::daemon::testing::TempDir;

namespace {
const char* kBase =
    "grid: {alpha: [0, 360, 20], beta: [0, 360, 20]}\n"
    "sigma: 2.0e-5\n"
    "run: {g_model: 9.81}\n";
}  // namespace

TEST_CASE("hardware.backend: fake is a simulated backend with its own stand name, the devices need no section",
          "[daemon][config]") {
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

TEST_CASE("run.plan_file: relative to the configuration file, read at load, a missing one is a configuration error",
          "[daemon][config]") {
  TempDir dir;
  std::filesystem::create_directories(dir / "sub");
  const DaemonConfig base = ParseDaemonConfig(std::string(kBase) + "hardware: {backend: fake}\n", "t.yaml");
  estimator::PlanOptions union_plan = base.plan;  // any plan will do; the union is quick
  union_plan.joint.joint = false;
  const estimator::Plan plan = estimator::ComputePlan(union_plan);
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
    CHECK_THAT(std::string(e.what()),
               Contains(dir / "sub/nope.yaml") && Contains("relative to the configuration file"));
  }
}

TEST_CASE("simulated backends serve the configured descriptions, what hardware.simulator sets itself wins",
          "[daemon][config][devices]") {
  const std::string devices = STANDCAL_SHIPPED_CONFIG_DIR "/devices/";
  // An inline block format is copied as it is; a command set by its file.
  const std::string inline_format =
      "block:\n  format:\n    name: inline-lines\n    encoding: lines\n    delimiter: \",\"\n"
      "    fields: {a1: 1, a2: 2, a3: 3}\n";
  const DaemonConfig c = ParseDaemonConfig(std::string(kBase) + inline_format +
                                               "turntable:\n  protocol: command\n  deadband_deg: 0.002\n"
                                               "  command: {description: " +
                                               devices +
                                               "turntable-scpi-decimal.yaml, transport: serial, serial: {device: "
                                               "/dev/ttyS9}}\nhardware: {backend: simulated}\n",
                                           "t.yaml");
  CHECK(c.block.format.name == "inline-lines");
  CHECK(c.hardware.simulator.block.format.name == "inline-lines");
  REQUIRE(c.hardware.simulator.command.enabled);
  CHECK(c.hardware.simulator.command.set.name == "scpi-decimal");
  CHECK(c.hardware.simulator.command.transport == sim::CommandServerOptions::Transport::kTcp);
  // The driver's link is a placeholder until standsim prints its endpoint.
  CHECK(c.turntable.command.transport == drivers::CommandOptions::Transport::kTcp);
  CHECK(c.hardware.simulator_yaml.find("inline-lines") != std::string::npos);
  CHECK_FALSE(std::isfinite(c.checks.accel_abs_max));  // decimal lines: no converter limit in the format

  // hardware.simulator's own block.format and command transport are kept.
  const DaemonConfig own = ParseDaemonConfig(
      std::string(kBase) + "block: {format: " + devices + "block-binary24-crc16modbus.yaml}\n" +
          "turntable:\n  protocol: command\n  deadband_deg: 0.002\n  command: {description: " + devices +
          "turntable-scpi-decimal.yaml, tcp: {port: 4001}}\n" +
          "hardware:\n  backend: simulated\n  simulator:\n    block: {format: standcal-22, scale: 2.0e-6}\n" +
          "    command: {description: " + devices + "turntable-scpi-decimal.yaml, transport: pty}\n",
      "t.yaml");
  CHECK(own.block.format.name == "binary24-crc16modbus");
  CHECK(own.hardware.simulator.block.format.name == "standcal-22");
  CHECK(own.hardware.simulator.command.transport == sim::CommandServerOptions::Transport::kPty);
  CHECK(own.turntable.command.transport == drivers::CommandOptions::Transport::kSerial);

  // Real hardware: nothing is served, the configured link is kept.
  const DaemonConfig real = ParseDaemonConfig(
      std::string(kBase) + "turntable:\n  protocol: command\n  deadband_deg: 0.002\n  command: {description: " +
          devices + "turntable-scpi-decimal.yaml, tcp: {host: 10.0.0.7, port: 4001}}\n" +
          "block: {serial: {device: /dev/ttyUSB0}}\nhardware: {backend: real}\n",
      "t.yaml");
  CHECK_FALSE(real.hardware.simulator.command.enabled);
  CHECK(real.turntable.command.host == "10.0.0.7");
  CHECK(real.turntable.command.port == 4001);
}

TEST_CASE("run.g_model is ĝ in block.unit: required for g and counts, refused when it cannot be gravity there",
          "[daemon][config]") {
  const std::string real =
      "grid: {alpha: [0, 360, 20], beta: [0, 360, 20]}\nsigma: 2.0e-5\nhardware: {backend: real}\n"
      "turntable: {tcp: {host: 10.0.0.2}}\n";
  auto error = [&](const std::string& yaml) {
    try {
      (void)ParseDaemonConfig(real + yaml, "t.yaml");
    } catch (const config::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string g = "block: {serial: {device: /dev/ttyUSB0}, unit: g, scale: 1.0e-6}\n";
  CHECK_THAT(error(g),
             Contains("run.g_model") && Contains("required when block.unit is g") && Contains("g_local / 9.80665"));
  CHECK_THAT(error(g + "run: {g_model: 9.81}\n"),
             Contains("run.g_model") && Contains("must be the local gravity in block.unit g (0.98"));
  CHECK(ParseDaemonConfig(real + g + "run: {g_model: 1.000915}\n", "t.yaml").run.g_model == 1.000915);
  const std::string counts = "block: {serial: {device: /dev/ttyUSB0}, unit: counts}\n";
  CHECK_THAT(error(counts), Contains("required when block.unit is counts"));
  CHECK(ParseDaemonConfig(real + counts + "run: {g_model: 1000915}\n", "t.yaml").run.g_model == 1000915);
  const std::string ms2 = "block: {serial: {device: /dev/ttyUSB0}}\n";
  CHECK(ParseDaemonConfig(real + ms2, "t.yaml").run.g_model == 9.80665);  // the default, standard gravity
  CHECK_THAT(error(ms2 + "run: {g_model: 1.0}\n"), Contains("must be the local gravity in block.unit m/s2 (9.7"));
}
