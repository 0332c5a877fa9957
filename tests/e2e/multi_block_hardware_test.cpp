// Several blocks on one fixture with hardware.backend: simulated
// (docs/configuration.md, "Several blocks"): the hardware factory starts
// standsim with one simulated block per `blocks:` entry, takes each block's
// pty from its endpoint lines (block-serial, block-serial-I) and builds one
// block driver per entry, each speaking its own entry's format (served to the
// simulator by ServeConfiguredDevices).
#include <catch2/catch.hpp>

#include "e2e_util.hpp"
#include "standcal/hardware/hardware.hpp"
#include "standcal/settings/daemon_config.hpp"

using namespace e2e;
using namespace standcal;

TEST_CASE("backend simulated, two blocks: two devices on standsim's two ptys, each streaming its own format",
          "[e2e][devices][blocks]") {
  const fs::path dir = TempDir("two-blocks");
  const std::string binary24 = std::string(STANDCAL_SOURCE_DIR) + "/config/devices/block-binary24-crc16modbus.yaml";
  const fs::path config = WriteConfig(dir, [&](YAML::Node& c) {
    c.remove("mounting");
    c["run"].remove("block_serial");
    c.remove("block");
    c["hardware"]["standsim_path"] = STANDSIM_BINARY;
    c["hardware"]["simulator"]["time_scale"] = 20;
    YAML::Node sim = c["hardware"]["simulator"];
    sim.remove("block");
    c["blocks"] = YAML::Load(
        "- {serial: TWO-1, mounting: {Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}\n"
        "- {serial: TWO-2, mounting: {Q: [[0, 1, 0], [0, 0, 1], [1, 0, 0]]}, block: {format: " +
        binary24 + "}}\n");
    sim["blocks"] = YAML::Load("- {}\n- {Q: [[0, 1, 0], [0, 0, 1], [1, 0, 0]], scale: 2.0e-6}\n");
  });
  const settings::DaemonConfig cfg = settings::LoadDaemonConfig(config.string());
  REQUIRE(cfg.blocks.size() == 2);
  REQUIRE(cfg.hardware.simulator.BlockCount() == 2);
  // The second entry's format is what the second simulated block writes; the first keeps the default frame.
  CHECK(cfg.hardware.simulator.Block(1).format.name == "binary24-crc16modbus");
  CHECK(cfg.hardware.simulator.Block(0).format.name != "binary24-crc16modbus");
  CHECK(cfg.blocks[1].device.scale == 2.0e-6);

  auto hw = hardware::MakeHardware(cfg, dir.string());
  INFO((hw.ok() ? std::string() : hw.error().message));
  REQUIRE(hw.ok());
  REQUIRE(hw->more_blocks.size() == 1);
  CHECK_THAT(hw->description, Catch::Contains("blocks "));
  CHECK(hw->block->Describe() != hw->more_blocks[0]->Describe());  // two ptys
  CHECK_THAT(hw->more_blocks[0]->Describe(), Catch::Contains("binary24-crc16modbus"));
  const Status connected = run::ConnectHardware(hw.value());
  INFO((connected.ok() ? std::string() : connected.error().message));
  REQUIRE(connected.ok());

  // Both stream intact frames reading about 1 g, on different axes (the second block's Q).
  std::array<std::array<double, 3>, 2> last{};
  for (size_t i = 0; i < 2; ++i) {
    drivers::AccelerometerBlock& b = i == 0 ? *hw->block : *hw->more_blocks[0];
    std::vector<drivers::BlockSample> samples;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (samples.size() < 200 && std::chrono::steady_clock::now() < deadline)
      REQUIRE(b.Poll(samples, std::chrono::milliseconds(100)).ok());
    INFO("block " << i);
    REQUIRE(samples.size() >= 200);
    last[i] = samples.back().reading;
    const auto& r = last[i];
    CHECK(std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) == Approx(9.81).margin(0.2));
    CHECK(b.Stats().frames_bad_crc == 0);
  }
  CHECK(last[0][2] == Approx(9.8).margin(0.2));  // identity: gravity on z
  CHECK(last[1][1] == Approx(9.8).margin(0.2));  // Q e3 = e2: gravity on y
  hw->more_blocks[0]->Close();
  hw->block->Close();

  // standsim's truth file lists both blocks.
  const YAML::Node truth = YAML::LoadFile((dir / "truth.yaml").string());
  CHECK(truth["blocks"].size() == 2);
  hw->keep_alive.reset();  // ends standsim before its directory goes
  fs::remove_all(dir);
}
