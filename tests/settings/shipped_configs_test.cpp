// The configuration files shipped in config/ (installed as examples and as
// /etc/standcal/standcal.yaml) load and validate as they are.
#include <catch2/catch.hpp>

#include <string>

#include "standcal/run/run.hpp"

using namespace standcal;

TEST_CASE("shipped configs: the example and demo configurations load and validate") {
  const std::string dir = STANDCAL_SHIPPED_CONFIG_DIR;
  const settings::DaemonConfig example = settings::LoadDaemonConfig(dir + "/standcal.example.yaml");
  CHECK(example.hardware.backend == settings::Backend::kReal);
  // A real block needs the settle phase after each move (reliability finding 11).
  CHECK(example.run.block_settle_min_s > 0);
  CHECK(example.run.block_settle_window_s > 0);
  const settings::DaemonConfig demo = settings::LoadDaemonConfig(dir + "/demo.yaml");
  CHECK(demo.hardware.backend == settings::Backend::kSimulated);
}

TEST_CASE("shipped configs: the command-set example serves its own descriptions to the simulator") {
  const std::string dir = STANDCAL_SHIPPED_CONFIG_DIR;
  const settings::DaemonConfig c = settings::LoadDaemonConfig(dir + "/command-stand.yaml");
  CHECK(c.hardware.backend == settings::Backend::kSimulated);
  CHECK(c.turntable.protocol == drivers::TurntableProtocol::kCommand);
  CHECK(c.turntable.command.set.name == "addressed-bam32");
  CHECK(c.block.format.name == "binary24-crc16modbus");
  // The simulator speaks the same: ServeConfiguredDevices copied both.
  REQUIRE(c.hardware.simulator.command.enabled);
  CHECK(c.hardware.simulator.command.set.name == c.turntable.command.set.name);
  CHECK(c.hardware.simulator.command.Address() == 8);
  drivers::BlockFormat served = c.hardware.simulator.block.format;
  served.source = c.block.format.source;  // the same file, perhaps spelt differently
  CHECK(served == c.block.format);
  CHECK(c.hardware.simulator_yaml.find(dir + "/devices/turntable-addressed-bam32.yaml") != std::string::npos);
  // The saturation check follows the 24-bit channels (not int32 counts).
  CHECK(c.checks.accel_abs_max == Approx(8388607 * 2e-6).epsilon(1e-9));
}

TEST_CASE("shipped configs: the several-blocks demo lists three blocks, each simulated, each with its own mounting") {
  const std::string dir = STANDCAL_SHIPPED_CONFIG_DIR;
  const settings::DaemonConfig c = settings::LoadDaemonConfig(dir + "/demo-blocks.yaml");
  REQUIRE(c.blocks.size() == 3);
  CHECK(c.blocks[0].serial == "SIM-0001");
  CHECK(c.blocks[2].serial == "SIM-0003");
  CHECK(c.hardware.simulator.BlockCount() == 3);
  for (size_t i = 0; i < 3; ++i) CHECK((c.blocks[i].plan.Q - c.hardware.simulator.Block(i).Q).norm() == 0);
  CHECK((c.blocks[1].plan.Q - c.blocks[0].plan.Q).norm() > 1);
  CHECK(c.blocks[2].plan.envelope.bias_max == 0.05);
  CHECK(c.blocks[1].plan.envelope.bias_max == 0.1);
}
