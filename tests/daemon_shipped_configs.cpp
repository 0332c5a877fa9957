// The configuration files shipped in config/ (installed as examples and as
// /etc/standcal/standcal.yaml) load and validate as they are.
#include <catch2/catch.hpp>

#include <string>

#include "standcal/daemon/run.hpp"

using namespace standcal;

TEST_CASE("shipped configs: the example and demo configurations load and validate") {
  const std::string dir = STANDCAL_SHIPPED_CONFIG_DIR;
  const daemon::DaemonConfig example = daemon::LoadDaemonConfig(dir + "/standcal.example.yaml");
  CHECK(example.hardware.backend == daemon::Backend::kReal);
  // A real block needs the settle phase after each move (reliability finding 11).
  CHECK(example.run.block_settle_min_s > 0);
  CHECK(example.run.block_settle_window_s > 0);
  const daemon::DaemonConfig demo = daemon::LoadDaemonConfig(dir + "/demo.yaml");
  CHECK(demo.hardware.backend == daemon::Backend::kSimulated);
}
