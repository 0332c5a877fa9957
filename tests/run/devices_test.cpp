// Whole calibrations on the fake backend with a block stream description
// from config/devices/ (docs/protocols.md §4): the simulator writes the
// configured format (ServeConfiguredDevices copies block.format into its
// options), the real block driver parses it, and the checks follow it.
#include "runloop_util.hpp"

using namespace runloop;

namespace {
const std::string kBinary24 = std::string(STANDCAL_SOURCE_DIR) + "/config/devices/block-binary24-crc16modbus.yaml";

void UseBinary24(YAML::Node& c) {
  c["block"]["format"] = kBinary24;
  c["hardware"]["simulator"]["block"]["scale"] = 2.0e-6;  // 24-bit channels: +-16.7 m/s^2
}
}  // namespace

TEST_CASE("fake backend, 24-bit block format with CRC-16/MODBUS: a full calibration within its bounds",
          "[runloop][devices]") {
  Harness h;
  UseBinary24(h.yaml);
  const DaemonConfig c = h.Config();
  CHECK(c.block.format.name == "binary24-crc16modbus");
  CHECK(c.hardware.simulator.block.format.name == "binary24-crc16modbus");
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
  std::ifstream sim(h.RunDir() / "simulator.yaml");
  const std::string served((std::istreambuf_iterator<char>(sim)), {});
  CHECK(Contains(served, kBinary24));
}

TEST_CASE("fake backend, 24-bit block format: a saturated converter is caught at the format's own limit",
          "[runloop][devices]") {
  Harness h;
  UseBinary24(h.yaml);
  h.yaml["hardware"]["simulator"]["faults"]["adc_saturate_next_position_ms"] = 5000;  // one attempt's settle and dwell
  // The int32 limit of the default frame would never be reached by 24-bit counts.
  CHECK(h.Config().checks.accel_abs_max == Approx(8388607 * 2.0e-6).epsilon(1e-9));
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);  // the saturated attempt is re-measured
  CHECK_FALSE(h.FailuresWith("saturated").empty());
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}
