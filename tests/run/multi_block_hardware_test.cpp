// Several blocks on one fixture (docs/configuration.md, "Several blocks"):
// the fake backend builds one block device per `blocks:` entry, each on its
// own simulated block's line, and each reads what an independent model of
// that block (tests/support/reference_model.hpp) says it reads at the stand's
// start attitude; truth.yaml lists every block; the report's truth reader
// gives each block's targets.
#include <array>

#include "reference_from_sim.hpp"
#include "reference_model.hpp"
#include "runloop_util.hpp"
#include "standcal/drivers/factory.hpp"
#include "standcal/report/simulated_truth.hpp"

using namespace runloop;

namespace {

// Three mountings that put the first block's axes in three different places.
const std::array<Eigen::Matrix3d, 3> kQ = {
    Eigen::Matrix3d::Identity(),
    (Eigen::Matrix3d() << 0, 1, 0, 0, 0, 1, 1, 0, 0).finished(),
    (Eigen::Matrix3d() << 0, -1, 0, 1, 0, 0, 0, 0, 1).finished(),
};

YAML::Node QYaml(const Eigen::Matrix3d& q) {
  YAML::Node rows(YAML::NodeType::Sequence);
  for (int r = 0; r < 3; ++r) rows.push_back(std::vector<double>{q(r, 0), q(r, 1), q(r, 2)});
  rows.SetStyle(YAML::EmitterStyle::Flow);
  return rows;
}

// The fault campaign's short run with `blocks:` of `n` entries (kQ) on a fake
// stand with `simulated` blocks of the same mountings (no warm-up: the
// readings at rest are the model's from the first sample).
YAML::Node BlocksYaml(size_t n, size_t simulated) {
  YAML::Node c = BaseYaml();
  c.remove("mounting");
  c["run"].remove("block_serial");
  c.remove("block");
  YAML::Node sim = c["hardware"]["simulator"];
  sim.remove("block");
  for (size_t i = 0; i < n; ++i) {
    YAML::Node e;
    e["serial"] = "MB-" + std::to_string(i + 1);
    e["mounting"]["Q"] = QYaml(kQ[i]);
    c["blocks"].push_back(e);
  }
  for (size_t i = 0; i < simulated; ++i) {
    YAML::Node b;
    b["Q"] = QYaml(kQ[i]);
    b["drift"] = std::vector<double>{0, 0, 0};
    b["warmup"]["amplitude"] = std::vector<double>{0, 0, 0};
    b["bias"] = std::vector<double>{0.01 * double(i + 1), -0.008, 0.015};  // each block its own bias too
    sim["blocks"].push_back(b);
  }
  return c;
}

DaemonConfig Parse(const YAML::Node& yaml) {
  YAML::Emitter out;
  out << yaml;
  return ParseDaemonConfig(std::string(out.c_str()) + "\n", "multi-block-test.yaml");
}

// What the simulated block `i` reads at encoder angles (α̃, β̃), from the
// simulator's options through the independent model, m/s².
Eigen::Vector3d ReferenceReading(const sim::SimOptions& o, size_t i, double alpha_reading, double beta_reading) {
  return reference::Reading(reference::FromSimOptions(o, i), alpha_reading, beta_reading);
}

// The mean of `n` samples of `block`, m/s² (the fake line advances the virtual clock).
Eigen::Vector3d MeanReading(drivers::AccelerometerBlock& block, size_t n) {
  std::vector<drivers::BlockSample> samples;
  for (int polls = 0; samples.size() < n && polls < 1000; ++polls) {
    const Status s = block.Poll(samples, std::chrono::milliseconds(50));
    INFO((s.ok() ? std::string() : s.error().message));
    REQUIRE(s.ok());
  }
  REQUIRE(samples.size() >= n);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < n; ++k)
    sum += Eigen::Vector3d(samples[k].reading[0], samples[k].reading[1], samples[k].reading[2]);
  return sum / double(n);
}

}  // namespace

TEST_CASE("fake backend, three blocks: one device each, reading what an independent model of each block says",
          "[runloop][hardware][blocks]") {
  const DaemonConfig c = Parse(BlocksYaml(3, 3));
  REQUIRE(c.blocks.size() == 3);
  REQUIRE(c.hardware.simulator.BlockCount() == 3);
  TempDir dir;
  FakeHardware parts;
  auto hw = MakeFakeHardware(c, dir.path().string(), nullptr, &parts);
  REQUIRE(hw.ok());
  REQUIRE(hw->block);
  REQUIRE(hw->more_blocks.size() == 2);
  CHECK(parts.rig->BlockCount() == 3);
  REQUIRE(hw->block_names.size() == 3);
  CHECK(hw->block_names[2] == "blocks[3] (serial MB-3)");
  const Status connected = ConnectHardware(hw.value());
  INFO((connected.ok() ? std::string() : connected.error().message));
  REQUIRE(connected.ok());

  const sim::SimOptions& o = c.hardware.simulator;
  const double alpha0 = o.stand.initial_deg[0] * M_PI / 180, beta0 = o.stand.initial_deg[1] * M_PI / 180;
  // 400 samples of 1e-3 m/s² white noise: the mean within 5e-5 (1 σ); 4e-4 is 8 σ.
  constexpr size_t kSamples = 400;
  constexpr double kTolerance = 4e-4;
  std::array<Eigen::Vector3d, 3> means;
  for (size_t i = 0; i < 3; ++i) {
    drivers::AccelerometerBlock& b = i == 0 ? *hw->block : *hw->more_blocks[i - 1];
    means[i] = MeanReading(b, kSamples);
    const Eigen::Vector3d expected = ReferenceReading(o, i, alpha0, beta0);
    INFO("block " << i << " mean " << means[i].transpose() << " expected " << expected.transpose());
    CHECK((means[i] - expected).cwiseAbs().maxCoeff() < kTolerance);
    CHECK(b.Stats().frames_bad_crc == 0);
  }
  // The mountings put gravity on different axes: the blocks read differently by about g.
  CHECK((means[0] - means[1]).norm() > 5);
  CHECK((means[1] - means[2]).norm() > 5);
  for (auto& b : hw->more_blocks) b->Close();
  hw->block->Close();

  // truth.yaml lists the three blocks, and the report's reader gives each its own.
  const YAML::Node truth = YAML::LoadFile((dir.path() / "truth.yaml").string());
  REQUIRE(truth["blocks"].IsSequence());
  CHECK(truth["blocks"].size() == 3);
  const auto t0 = report::SimulatedTruth(c, dir.path().string());
  const auto b0 = report::SimulatedTruthOfBlock(c, dir.path().string(), 0);
  const auto b1 = report::SimulatedTruthOfBlock(c, dir.path().string(), 1);
  const auto b2 = report::SimulatedTruthOfBlock(c, dir.path().string(), 2);
  REQUIRE(t0.size() == 18);
  REQUIRE(b1.size() == 18);
  REQUIRE(b2.size() == 18);
  CHECK(b0 == t0);  // the first block's truth is the top level's
  CHECK(report::SimulatedTruthOfBlock(c, dir.path().string(), 3).empty());
  // The stand's targets are shared, the blocks' own (here w1, the first bias) differ.
  const auto value = [](const std::vector<std::pair<std::string, double>>& t, const std::string& name) {
    for (const auto& [k, v] : t)
      if (k == name) return v;
    FAIL("no target " << name);
    return 0.0;
  };
  CHECK(value(b1, "kappa") == value(b0, "kappa"));
  CHECK(value(b2, "kappa") == value(b0, "kappa"));
  CHECK(value(b1, "w1") == Approx(0.02 / o.gravity.g_model).epsilon(1e-9));
  CHECK(value(b2, "w1") == Approx(0.03 / o.gravity.g_model).epsilon(1e-9));
}

TEST_CASE("fake backend, one block: truth.yaml keeps its single-block top level, blocks: lists the one",
          "[runloop][hardware][blocks]") {
  const DaemonConfig c = Parse(BaseYaml());
  TempDir dir;
  auto hw = MakeFakeHardware(c, dir.path().string());
  REQUIRE(hw.ok());
  CHECK(hw->more_blocks.empty());
  const YAML::Node truth = YAML::LoadFile((dir.path() / "truth.yaml").string());
  // The top-level keys that readers of one block use, as before blocks:.
  for (const char* key : {"seed", "gamma_structure", "physical", "x", "targets", "targets_first_order", "units"})
    CHECK(truth[key].IsDefined());
  REQUIRE(truth["blocks"].size() == 1);
  CHECK(truth["blocks"][0]["targets"]["A1"]["w1"].as<double>() == truth["targets"]["A1"]["w1"].as<double>());
  CHECK(report::SimulatedTruthOfBlock(c, dir.path().string(), 0) == report::SimulatedTruth(c, dir.path().string()));
}

TEST_CASE("fake backend: two blocks: entries but one simulated block is refused naming hardware.simulator.blocks",
          "[runloop][hardware][blocks]") {
  std::string message;
  try {
    (void)Parse(BlocksYaml(2, 1));
  } catch (const config::ConfigError& e) {
    message = std::string(e.key()) + ": " + e.what();
  }
  CHECK_THAT(message, Catch::Contains("hardware.simulator.blocks") && Catch::Contains("2 blocks"));
}

TEST_CASE("several blocks: a block that cannot be opened is named, and the turntable is not spoken to",
          "[runloop][hardware][blocks]") {
  const DaemonConfig c = Parse(BlocksYaml(2, 2));
  TempDir dir;
  FakeHardware parts;
  auto hw = MakeFakeHardware(c, dir.path().string(), nullptr, &parts);
  REQUIRE(hw.ok());
  REQUIRE(hw->more_blocks.size() == 1);
  // The second block on a port that does not exist (the real driver).
  drivers::BlockOptions missing = c.blocks[1].device;
  missing.serial.device = (dir.path() / "no-such-tty").string();
  missing.transport = drivers::TransportKind::kTermios;
  hw->more_blocks[0] = drivers::MakeBlock(missing);
  const Status connected = ConnectHardware(hw.value());
  REQUIRE_FALSE(connected.ok());
  CHECK_THAT(connected.error().message, Catch::Contains("blocks[2] (serial MB-2)"));
  CHECK(hw->turntable == nullptr);
}

TEST_CASE("several blocks: this version's run refuses them before it stores anything or builds its hardware",
          "[runloop][hardware][blocks]") {
  Harness h;
  h.yaml = BlocksYaml(2, 2);
  int built = 0;
  h.on_hardware = [&](FakeHardware&) { ++built; };
  const RunSummary s = h.Run();
  CHECK_FALSE(s.completed);
  CHECK_THAT(s.message, Catch::Contains("2 blocks are configured") && Catch::Contains("measures one block"));
  CHECK(built == 0);
  CHECK(fs::is_empty(h.data()));
}

TEST_CASE("backend real, two blocks: one driver per entry, and the lock's description lists both ports",
          "[runloop][hardware][blocks]") {
  YAML::Node y = BlocksYaml(2, 0);
  y["hardware"] = YAML::Load("{backend: real}");
  y["turntable"]["transport"] = "tcp";
  y["turntable"]["tcp"] = YAML::Load("{host: 10.0.0.7, port: 502}");
  y["blocks"][0]["block"] = YAML::Load("{serial: {device: /dev/ttyUSB0}}");
  y["blocks"][1]["block"] = YAML::Load("{serial: {device: /dev/ttyUSB1}}");
  const DaemonConfig c = Parse(y);
  REQUIRE(c.blocks.size() == 2);
  CHECK(DescribeStand(c) == "stand: modbus-tcp 10.0.0.7:502, blocks /dev/ttyUSB0, /dev/ttyUSB1");
  auto hw = MakeHardware(c, "/nonexistent-run-dir");
  REQUIRE(hw.ok());
  REQUIRE(hw->more_blocks.size() == 1);
  CHECK_THAT(hw->block->Describe(), Catch::Contains("/dev/ttyUSB0"));
  CHECK_THAT(hw->more_blocks[0]->Describe(), Catch::Contains("/dev/ttyUSB1"));
  // One block keeps the description the lock has always had.
  YAML::Node one = BaseYaml();
  one["hardware"] = YAML::Load("{backend: real}");
  one["turntable"]["transport"] = "tcp";
  one["turntable"]["tcp"] = YAML::Load("{host: 10.0.0.7, port: 502}");
  one["block"]["serial"]["device"] = "/dev/ttyUSB0";
  CHECK(DescribeStand(Parse(one)) == "stand: modbus-tcp 10.0.0.7:502, block /dev/ttyUSB0");
}
