// The blocks on the fixture: `blocks:` and the single block of a file
// without it (block_entries.hpp, daemon_config.hpp).
#include <catch2/catch.hpp>

#include <string>

#include "standcal/config/section.hpp"
#include "standcal/settings/daemon_config.hpp"

using namespace standcal;
using namespace standcal::settings;
using Catch::Contains;

namespace {
const char* kBase =
    "grid: {alpha: [0, 360, 20], beta: [0, 360, 20]}\n"
    "sigma: 2.0e-5\n"
    "bounds: {v_max: [0.005, 0.005, 0.005], u_max: {'12': 0.004, '13': 0.004, '23': 0.004}, bias_max: 0.08}\n"
    "hardware: {backend: fake}\n";

const char* kThree =
    "blocks:\n"
    "  - {serial: A-1, mounting: {Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}\n"
    "  - serial: A-2\n"
    "    mounting: {Q: [[0, 1, 0], [0, 0, 1], [1, 0, 0]]}\n"
    "    bounds: {u_max: {'12': 0.002}, scale_max: 0.05}\n"
    "  - {serial: A-3, mounting: {angles_deg: [30, 20, 45]}}\n";

std::string ConfigErrorOf(const std::string& text) {
  try {
    (void)ParseDaemonConfig(text, "t.yaml");
  } catch (const config::ConfigError& e) {
    return std::string(e.key()) + ": " + e.what();
  }
  return "(no error)";
}
}  // namespace

TEST_CASE("blocks: a file without it is one block: the top-level mounting, block and run.block_serial",
          "[daemon][config][blocks]") {
  const DaemonConfig c = ParseDaemonConfig(std::string(kBase) +
                                               "mounting: {Q: [[0, 1, 0], [0, 0, 1], [1, 0, 0]]}\n"
                                               "run: {g_model: 9.81, block_serial: SN-9}\n",
                                           "t.yaml");
  REQUIRE(c.blocks.size() == 1);
  CHECK(c.blocks[0].serial == "SN-9");
  CHECK(c.run.block_serial == "SN-9");
  CHECK(c.blocks[0].key == "block");
  CHECK(c.blocks[0].plan.Q(0, 1) == 1.0);
  CHECK(c.plan.Q == c.blocks[0].plan.Q);
  CHECK(c.blocks[0].device.sample_rate_hz == c.block.sample_rate_hz);
  CHECK(c.blocks[0].plan.bounds.u12 == 0.004);
  CHECK(c.blocks[0].plan.envelope.bias_max == 0.08);
}

TEST_CASE("blocks: each entry's serial, mounting and own bounds, the rest shared, the first is the run's block",
          "[daemon][config][blocks]") {
  const DaemonConfig c = ParseDaemonConfig(std::string(kBase) + "run: {g_model: 9.81}\n" + kThree, "t.yaml");
  REQUIRE(c.blocks.size() == 3);
  CHECK(c.blocks[0].serial == "A-1");
  CHECK(c.blocks[1].serial == "A-2");
  CHECK(c.blocks[2].serial == "A-3");
  CHECK(c.blocks[1].key == "blocks[2]");
  CHECK(c.run.block_serial == "A-1");
  CHECK(c.plan.Q == c.blocks[0].plan.Q);
  CHECK(c.blocks[0].plan.Q.isIdentity());
  CHECK(c.blocks[1].plan.Q(0, 1) == 1.0);
  CHECK(c.blocks[1].plan.Q(2, 0) == 1.0);
  // angles_deg: Q = Rz(c)·Ry(b)·Rx(a) (MODEL.md §8), checked against the estimator's own builder.
  const double d = estimator::kDegToRad;
  CHECK((c.blocks[2].plan.Q - estimator::MountingFromAngles(30 * d, 20 * d, 45 * d)).norm() < 1e-15);
  // Own bounds where given, the top level's otherwise; the stand's v_max is everyone's.
  CHECK(c.blocks[1].plan.bounds.u12 == 0.002);
  CHECK(c.blocks[1].plan.bounds.u13 == 0.004);
  CHECK(c.blocks[1].plan.envelope.scale_max == 0.05);
  CHECK(c.blocks[2].plan.envelope.scale_max == c.blocks[0].plan.envelope.scale_max);
  CHECK(c.blocks[1].plan.envelope.bias_max == 0.08);
  for (const auto& b : c.blocks) {
    CHECK(b.plan.bounds.v_max == c.plan.bounds.v_max);
    CHECK(b.plan.grid.alpha.step_deg == 20);
    CHECK(b.plan.sigma == c.plan.sigma);
    CHECK(b.plan.motion.dwell_s == c.plan.motion.dwell_s);
  }
}

TEST_CASE("blocks: refused shapes name the key and what is allowed", "[daemon][config][blocks]") {
  const std::string base = std::string(kBase) + "run: {g_model: 9.81}\n";
  CHECK_THAT(ConfigErrorOf(base + kThree + "mounting: {Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}\n"),
             Contains("mounting: ") && Contains("each blocks entry has its own"));
  CHECK_THAT(ConfigErrorOf(base + kThree + "block: {sample_rate_hz: 100}\n"),
             Contains("block: ") && Contains("blocks"));
  CHECK_THAT(ConfigErrorOf(std::string(kBase) + "run: {g_model: 9.81, block_serial: X}\n" + kThree),
             Contains("run.block_serial: ") && Contains("serial"));
  CHECK_THAT(ConfigErrorOf(base + "blocks: []\n"), Contains("blocks: ") && Contains("1 to 8"));
  std::string nine = base + "blocks:\n";
  for (int i = 0; i < 9; ++i)
    nine += "  - {serial: S" + std::to_string(i) + ", mounting: {Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}\n";
  CHECK_THAT(ConfigErrorOf(nine), Contains("blocks: ") && Contains("1 to 8"));
  CHECK_THAT(ConfigErrorOf(base + "blocks:\n  - {serial: A, mounting: {Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}\n"
                                  "  - {serial: A, mounting: {Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}\n"),
             Contains("blocks[2].serial: ") && Contains("already"));
  CHECK_THAT(ConfigErrorOf(base + "blocks:\n  - {serial: A}\n"),
             Contains("blocks[1].mounting: ") && Contains("required"));
  CHECK_THAT(ConfigErrorOf(base + "blocks:\n  - {mounting: {Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}\n"),
             Contains("blocks[1].serial"));
  CHECK_THAT(ConfigErrorOf(base + "blocks:\n  - {serial: a/b, mounting: {Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}\n"),
             Contains("blocks[1].serial: ") && Contains("'/'"));
  CHECK_THAT(
      ConfigErrorOf(base + "blocks:\n  - {serial: A, mounting: {Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}, colour: red}\n"),
      Contains("blocks[1]") && Contains("colour"));
  CHECK_THAT(ConfigErrorOf(base + "blocks:\n  - {serial: A, mounting: {Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}, "
                                  "bounds: {v_max: [0.001, 0.001, 0.001]}}\n"),
             Contains("blocks[1].bounds") && Contains("v_max"));
  CHECK_THAT(ConfigErrorOf(base + "blocks:\n  - {serial: A, mounting: {Q: [[1, 1, 0], [0, 1, 0], [0, 0, 1]]}}\n"),
             Contains("blocks[1].mounting.Q: ") && Contains("rotation"));
  CHECK_THAT(ConfigErrorOf(base + "blocks: {serial: A}\n"), Contains("blocks: ") && Contains("a list"));
}
