// Several blocks on the one stand (`blocks:`): options, the rig, the in-process
// devices and standsim itself serving a pty per block. Readings are checked
// against tests/support/reference_model.hpp (an independent implementation of
// MODEL.md §8) from each block's truth.
#include <yaml-cpp/yaml.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>

#include "reference_from_sim.hpp"
#include "reference_model.hpp"
#include "sim_test_util.hpp"
#include "standcal/common/virtual_clock.hpp"
#include "standcal/config/section.hpp"
#include "standcal/drivers/factory.hpp"
#include "standcal/sim/endpoints.hpp"
#include "standcal/sim/exact_model.hpp"
#include "standcal/sim/in_process_devices.hpp"
#include "standcal/sim/rig.hpp"
#include "standcal/sim/simulator.hpp"
#include "temp_dir.hpp"

using namespace standcal;
using namespace std::chrono_literals;
using Catch::Contains;

namespace {
constexpr double kDeg = M_PI / 180.0;

sim::SimOptions Load(const std::string& text) {
  return sim::LoadSimOptions(config::Section::LoadString(text, "sim.yaml"));
}
std::string LoadError(const std::string& text) {
  try {
    Load(text);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

uint64_t Fnv1a(const std::vector<uint8_t>& bytes) {
  uint64_t h = 1469598103934665603ULL;
  for (uint8_t b : bytes) h = (h ^ b) * 1099511628211ULL;
  return h;
}

// The reference model's block from one block's `physical:` in truth.yaml.
reference::Block ReferenceFromTruth(const YAML::Node& physical) {
  reference::Block r;
  r.kappa = physical["kappa"].as<double>();
  r.alpha_star = physical["alpha_star"].as<double>();
  r.epsilon = physical["epsilon"].as<double>();
  r.dalpha = physical["dalpha"].as<double>();
  r.dbeta = physical["dbeta"].as<double>();
  for (int row = 0; row < 3; ++row) {
    for (int c = 0; c < 3; ++c) {
      r.Q(row, c) = physical["Q"][row][c].as<double>();
      r.gamma_off(row, c) = row == c ? 0.0 : physical["Gamma"]["plus"][row][c].as<double>();
    }
    r.gamma_plus(row) = physical["gamma_plus"][row].as<double>();
    r.gamma_minus(row) = physical["gamma_minus"][row].as<double>();
    r.vartheta(row) = physical["vartheta"][row].as<double>();
    r.bias(row) = physical["bias"][row].as<double>();
  }
  r.g = physical["g"].as<double>();
  r.g_model = physical["g_model"].as<double>();
  return r;
}

// Q of `mounting: [a, b, c]` (degrees), MODEL.md §8's frame rotations
// Rz(c) Ry(b) Rx(a), column by column with the reference's quaternions.
Eigen::Matrix3d MountingQ(double a_deg, double b_deg, double c_deg) {
  Eigen::Matrix3d q;
  for (int j = 0; j < 3; ++j)
    q.col(j) = reference::FrameZ(
        c_deg * kDeg, reference::FrameY(b_deg * kDeg, reference::FrameX(a_deg * kDeg, Eigen::Vector3d::Unit(j))));
  return q;
}

double Correlation(const std::vector<double>& x, const std::vector<double>& y) {
  const size_t n = std::min(x.size(), y.size());
  double mx = 0, my = 0;
  for (size_t i = 0; i < n; ++i) mx += x[i], my += y[i];
  mx /= double(n);
  my /= double(n);
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < n; ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  return sxy / std::sqrt(sxx * syy);
}

const char* const kThreeBlocks = R"(seed: 11
time_scale: 10
stand: {initial_deg: [30, 120]}
blocks:
  - {warmup: {amplitude: 0}, drift: 0}
  - mounting: [90, 0, 0]
    bias: [0.02, 0.01, -0.03]
    vartheta: [-0.5e-3, 0.7e-3, 0.2e-3]
    gamma_plus: [2e-3, 1e-3, -1e-3]
    warmup: {amplitude: 0}
    drift: 0
  - mounting: [0, 90, 45]
    bias: [-0.01, 0.02, 0.005]
    vartheta: [1.5e-3, 0, -1e-3]
    gamma_minus: [-2e-3, 2e-3, 1e-3]
    warmup: {amplitude: 0}
    drift: 0
)";
const std::array<std::array<double, 3>, 3> kMountings{{{0, 0, 0}, {90, 0, 0}, {0, 90, 45}}};
}  // namespace

// ---------------------------------------------------------------- options

TEST_CASE("blocks: a list of 1 to 8 blocks, block: a list of one, never both", "[sim][multiblock]") {
  const sim::SimOptions one = Load("block: {mounting: [0, 90, 0]}\n");
  CHECK(one.BlockCount() == 1);
  CHECK(one.Block(0).Q.isApprox(MountingQ(0, 90, 0), 1e-12));

  const sim::SimOptions three = Load(kThreeBlocks);
  REQUIRE(three.BlockCount() == 3);
  for (size_t i = 0; i < 3; ++i) {
    INFO("block " << i);
    CHECK(three.Block(i).Q.isApprox(MountingQ(kMountings[i][0], kMountings[i][1], kMountings[i][2]), 1e-12));
    CHECK(three.Block(i).warmup.amplitude.isZero());
  }
  CHECK(&three.Block(0) == &three.block);  // the first block is `block` for readers of one
  CHECK(three.Block(1).bias == Eigen::Vector3d(0.02, 0.01, -0.03));
  CHECK(three.Block(2).gamma_minus == Eigen::Vector3d(-2e-3, 2e-3, 1e-3));
  CHECK(three.Block(2).bias != three.Block(1).bias);
  // Keys not given keep the defaults, per block.
  CHECK(three.Block(2).gamma_plus == sim::BlockOptions().gamma_plus);

  // Distinct seeds per block; the first keeps the one-block seed.
  CHECK(three.BlockSeed(0) == three.seed * 2 + 2);
  CHECK(three.BlockSeed(1) != three.BlockSeed(0));
  CHECK(three.BlockSeed(2) != three.BlockSeed(1));
  CHECK(three.BlockSeed(1) != three.StandSeed());

  const std::string both = LoadError("block: {noise: 0}\nblocks: [{noise: 0}]\n");
  CHECK_THAT(both, Contains("sim.yaml"));
  CHECK_THAT(both, Contains("blocks"));
  CHECK_THAT(both, Contains("not both"));

  std::string nine = "blocks:\n";
  for (int i = 0; i < 9; ++i) nine += "  - {}\n";
  CHECK_THAT(LoadError(nine), Contains("1 to 8"));
  CHECK_THAT(LoadError("blocks: []\n"), Contains("1 to 8"));
  CHECK_THAT(LoadError("blocks: {noise: 0}\n"), Contains("1 to 8"));
  std::string eight = "blocks:\n";
  for (int i = 0; i < 8; ++i) eight += "  - {}\n";
  CHECK(Load(eight).BlockCount() == 8);

  // An entry's error names the entry and its key.
  const std::string bad = LoadError("blocks:\n  - {}\n  - {mounting: [1, 2]}\n");
  CHECK_THAT(bad, Contains("blocks[1].mounting"));
  CHECK_THAT(LoadError("blocks:\n  - {}\n  - {nosie: 1}\n"), Contains("blocks[1].nosie"));

  // Validate(): at most 8 blocks, each block valid.
  sim::SimOptions o;
  o.more_blocks.resize(7);
  CHECK(o.Validate().ok());
  o.more_blocks.emplace_back();
  REQUIRE_FALSE(o.Validate().ok());
  CHECK_THAT(o.Validate().error().message, Contains("at most 8"));
  o.more_blocks.resize(2);
  o.more_blocks[1].sample_rate_hz = 0;
  REQUIRE_FALSE(o.Validate().ok());
  CHECK_THAT(o.Validate().error().message, Contains("blocks[2]"));
}

// ---------------------------------------------------------------- the rig

TEST_CASE("rig with several blocks: the first block's stream is bit-identical to a one-block run",
          "[sim][multiblock]") {
  sim::SimOptions o;
  o.seed = 5;
  sim::Rig one(o);
  one.ApplyStartFaults();
  std::vector<uint8_t> bytes;
  one.AdvanceTo(3.0, bytes);
  // Pinned with the simulator before `blocks:` existed (same options, seed 5).
  CHECK(bytes.size() == 6600);
  CHECK(Fnv1a(bytes) == 0x1a3d99bdc4918128ULL);

  o.more_blocks.resize(2);  // two more blocks with the same options: only the random streams differ
  sim::Rig three(o);
  three.ApplyStartFaults();
  REQUIRE(three.BlockCount() == 3);
  std::vector<std::vector<uint8_t>> lines;
  three.AdvanceTo(3.0, lines);
  REQUIRE(lines.size() == 3);
  CHECK(Fnv1a(lines[0]) == Fnv1a(bytes));
  CHECK(lines[1].size() == bytes.size());
  CHECK(lines[1] != lines[0]);
  CHECK(lines[2] != lines[1]);
  CHECK(three.stand().ReadEncoderCounts(0) == one.stand().ReadEncoderCounts(0));
}

TEST_CASE("in-process rig with two blocks: two block devices, each reading its own mounting, errors and format",
          "[sim][multiblock][inprocess]") {
  sim::SimOptions o;
  o.stand.initial_deg = {40, 250};
  o.block.warmup.amplitude.setZero();
  o.block.drift.setZero();
  sim::BlockOptions second = o.block;
  second.Q = MountingQ(0, -90, 30);
  second.bias = Eigen::Vector3d(-0.02, 0.03, 0.01);
  second.vartheta = Eigen::Vector3d(1e-3, 1e-3, -2e-3);
  // Its own stream format too: a 24-bit frame with a CRC-16 (config/devices).
  const sim::SimOptions binary24 = Load(std::string("block: {format: ") + STANDCAL_DEVICES_DIR +
                                        "/block-binary24-crc16modbus.yaml, scale: 2.0e-6}\n");
  second.format = binary24.block.format;
  second.scale = binary24.block.scale;
  o.more_blocks.push_back(second);
  REQUIRE(o.Validate().ok());
  CHECK(o.Block(1).format.name != o.Block(0).format.name);  // a driver of the other format would read nothing

  auto clock = std::make_shared<VirtualWallClock>();
  auto rig = std::make_shared<sim::InProcessRig>(o, clock);
  REQUIRE(rig->BlockCount() == 2);
  std::vector<std::unique_ptr<drivers::AccelerometerBlock>> blocks;
  for (size_t i = 0; i < 2; ++i) {
    drivers::BlockOptions b;
    b.serial.device = "in-process";
    b.sample_rate_hz = o.Block(i).sample_rate_hz;
    b.scale = o.Block(i).scale;
    b.format = o.Block(i).format;
    blocks.push_back(drivers::MakeBlock(b, std::make_unique<sim::InProcessSerialLine>(rig, i)));
    REQUIRE(blocks.back()->Open().ok());
  }
  std::array<std::vector<drivers::BlockSample>, 2> samples;
  while (clock->Elapsed().count() < 10.0)
    for (size_t i = 0; i < 2; ++i) REQUIRE(blocks[i]->Poll(samples[i], 5ms).ok());
  std::array<Eigen::Vector3d, 2> mean;
  for (size_t i = 0; i < 2; ++i) {
    INFO("block " << i);
    REQUIRE(samples[i].size() == Approx(1000).margin(3));
    for (size_t k = 1; k < samples[i].size(); ++k) REQUIRE(samples[i][k].counter == samples[i][k - 1].counter + 1);
    mean[i].setZero();
    for (const auto& s : samples[i]) mean[i] += Eigen::Vector3d(s.reading[0], s.reading[1], s.reading[2]);
    mean[i] /= double(samples[i].size());
    const Eigen::Vector3d expect = reference::Reading(reference::FromSimOptions(o, i), 40 * kDeg, 250 * kDeg);
    // 1e-3 m/s² white noise over 1000 samples: σ of the mean 3.2e-5.
    CHECK(blocks[i]->Stats().frames_bad_crc == 0);
    for (int p = 0; p < 3; ++p) CHECK(mean[i](p) == Approx(expect(p)).margin(2e-4));
    CHECK(blocks[i]->Stats().samples_missing == 0);
  }
  CHECK((mean[0] - mean[1]).cwiseAbs().maxCoeff() > 1.0);  // the two really read different things

  // The fake backend's truth file: both blocks, each with its own mounting.
  const YAML::Node truth = YAML::Load(sim::TruthFileYaml(o));
  REQUIRE(truth["blocks"].size() == 2);
  for (size_t i = 0; i < 2; ++i) {
    const reference::Block b = ReferenceFromTruth(truth["blocks"][i]["physical"]);
    CHECK((b.Q - o.Block(i).Q).cwiseAbs().maxCoeff() < 1e-15);
    CHECK((b.bias - o.Block(i).bias).cwiseAbs().maxCoeff() < 1e-15);
  }
  CHECK(ReferenceFromTruth(truth["physical"]).Q == ReferenceFromTruth(truth["blocks"][0]["physical"]).Q);
}

// ---------------------------------------------------------------- standsim

TEST_CASE(
    "standsim with three blocks of different Q: a pty each streaming its own readings, the endpoint lines and "
    "truth.yaml list all three",
    "[sim][standsim][multiblock]") {
  standcal::testing::ScratchDir dir("standsim-blocks");
  const std::string config = (dir.path / "sim.yaml").string(), truth_file = (dir.path / "truth.yaml").string();
  std::ofstream(config) << kThreeBlocks;
  simtest::StandsimProcess p({STANDSIM_PATH, "--config", config, "--truth-out", truth_file});

  // Endpoint lines: the numbered blocks first, block-serial (the first block) last.
  REQUIRE(p.lines().size() == 4);
  CHECK(p.lines()[0].rfind("modbus-tcp 127.0.0.1:", 0) == 0);
  CHECK(p.lines()[1].rfind("block-serial-1 /dev/pts/", 0) == 0);
  CHECK(p.lines()[2].rfind("block-serial-2 /dev/pts/", 0) == 0);
  CHECK(p.lines()[3].rfind("block-serial /dev/pts/", 0) == 0);
  const std::vector<std::string> paths = p.BlockPaths();
  REQUIRE(paths.size() == 3);
  CHECK(paths[0] == p.BlockPath());
  CHECK(paths[0] != paths[1]);
  CHECK(paths[1] != paths[2]);
  CHECK(paths[0] != paths[2]);

  // truth.yaml: the first block's at the top (as with one block), all three in blocks:.
  const YAML::Node truth = YAML::LoadFile(truth_file);
  REQUIRE(truth["blocks"].IsSequence());
  REQUIRE(truth["blocks"].size() == 3);
  CHECK(truth["seed"].as<int>() == 11);
  std::array<reference::Block, 3> ref;
  for (size_t i = 0; i < 3; ++i) {
    INFO("block " << i);
    const YAML::Node b = truth["blocks"][i];
    CHECK(b["index"].as<size_t>() == i);
    CHECK(b["gamma_structure"].as<std::string>() == "lower");
    ref[i] = ReferenceFromTruth(b["physical"]);
    const Eigen::Matrix3d q = MountingQ(kMountings[i][0], kMountings[i][1], kMountings[i][2]);
    CHECK((ref[i].Q - q).cwiseAbs().maxCoeff() < 1e-12);
    // Its 18 targets, A1 (a lower Γ), from the reference model: in estimator::Targets() order.
    const Eigen::Matrix<double, 18, 1> targets = reference::Targets(ref[i]);
    const YAML::Node a1 = b["targets"]["A1"];
    REQUIRE(a1.size() == 18);
    int k = 0;
    for (const auto& kv : a1) {
      INFO(kv.first.as<std::string>());
      CHECK(kv.second.as<double>() == Approx(targets(k++)).margin(1e-9));
    }
  }
  CHECK(truth["physical"]["bias"][2].as<double>() == truth["blocks"][0]["physical"]["bias"][2].as<double>());
  CHECK(truth["targets"]["A1"]["w3"].as<double>() == truth["blocks"][0]["targets"]["A1"]["w3"].as<double>());
  CHECK(truth["blocks"][1]["targets"]["A1"]["w1"].as<double>() == Approx(0.02 / 9.81));

  // The stand at its known attitude (30°, 120°), read over Modbus.
  auto c = simtest::ModbusClient::Tcp(p.TcpPort());
  REQUIRE(c.Connect());
  CHECK(std::abs(c.ReadInt32(sim::reg::kAlphaActual) - 300000) <= 3);
  CHECK(std::abs(c.ReadInt32(sim::reg::kBetaActual) - 1200000) <= 3);

  // Each pty streams its block's frames: 2000 of each, averaged.
  std::vector<std::unique_ptr<simtest::BlockReader>> readers;
  for (const auto& path : paths) readers.push_back(std::make_unique<simtest::BlockReader>(path));
  constexpr size_t kFrames = 2000;
  REQUIRE(simtest::WaitUntil(
      [&] {
        bool all = true;
        for (auto& r : readers) {
          r->Pump(1ms);
          all = all && r->frames().size() >= kFrames + 50;
        }
        return all;
      },
      20s));
  std::array<Eigen::Vector3d, 3> mean;
  std::array<std::map<uint32_t, double>, 3> noise_x;  // accelerometer 1's residual by counter
  for (size_t i = 0; i < 3; ++i) {
    INFO("block " << i << " at " << paths[i]);
    const auto& frames = readers[i]->frames();
    CHECK(readers[i]->stats().frames_bad_crc == 0);
    CHECK(readers[i]->stats().samples_missing == 0);
    mean[i].setZero();
    for (size_t k = 50; k < 50 + kFrames; ++k)
      for (int a = 0; a < 3; ++a) mean[i](a) += frames[k].counts[a] * 1e-6;
    mean[i] /= double(kFrames);
    const Eigen::Vector3d expect = reference::Reading(ref[i], 30 * kDeg, 120 * kDeg);
    INFO("mean " << mean[i].transpose() << ", reference " << expect.transpose());
    // 1e-3 m/s² white noise over 2000 frames: σ of the mean 2.2e-5.
    for (int a = 0; a < 3; ++a) CHECK(mean[i](a) == Approx(expect(a)).margin(1.5e-4));
    for (size_t k = 50; k < 50 + kFrames; ++k) noise_x[i][frames[k].counter] = frames[k].counts[0] * 1e-6 - expect(0);
  }
  // Different mountings: different readings (the check above is not vacuous) ...
  CHECK((mean[0] - mean[1]).cwiseAbs().maxCoeff() > 1.0);
  CHECK((mean[1] - mean[2]).cwiseAbs().maxCoeff() > 1.0);
  // ... and their own noise: the residuals of the same sample instants are uncorrelated.
  for (size_t i = 0; i < 3; ++i) {
    const size_t j = (i + 1) % 3;
    std::vector<double> x, y;
    for (const auto& [counter, v] : noise_x[i])
      if (auto it = noise_x[j].find(counter); it != noise_x[j].end()) {
        x.push_back(v);
        y.push_back(it->second);
      }
    INFO("blocks " << i << " and " << j << ": " << x.size() << " common instants");
    REQUIRE(x.size() > 500);
    CHECK(std::abs(Correlation(x, y)) < 0.15);
  }
  CHECK(p.Terminate() == 0);
}

TEST_CASE("standsim: block: with blocks:, or nine blocks, is a configuration error naming the key",
          "[sim][standsim][multiblock]") {
  standcal::testing::ScratchDir dir("standsim-blocks");
  const std::string both = (dir.path / "both.yaml").string(), nine = (dir.path / "nine.yaml").string();
  std::ofstream(both) << "block: {noise: 0}\nblocks:\n  - {noise: 0}\n";
  std::string text = "blocks:\n";
  for (int i = 0; i < 9; ++i) text += "  - {mounting: [0, 0, " + std::to_string(10 * i) + "]}\n";
  std::ofstream(nine) << text;
  int st = 0;
  std::string err = simtest::Run(std::string(STANDSIM_PATH) + " --config " + both + " 2>&1", &st);
  CHECK(st == 2);
  CHECK_THAT(err, Contains(both));
  CHECK_THAT(err, Contains("blocks"));
  CHECK_THAT(err, Contains("not both"));
  err = simtest::Run(std::string(STANDSIM_PATH) + " --config " + nine + " 2>&1", &st);
  CHECK(st == 2);
  CHECK_THAT(err, Contains(nine));
  CHECK_THAT(err, Contains("blocks"));
  CHECK_THAT(err, Contains("1 to 8"));
}

TEST_CASE("endpoints: block-serial-I lines before block-serial, parsed into every block's path", "[sim][multiblock]") {
  sim::Endpoints e;
  e.tcp_port = 1502;
  e.block_path = "/dev/pts/7";
  e.block_paths = {"/dev/pts/7", "/dev/pts/8", "/dev/pts/9"};
  const auto lines = e.Lines();
  CHECK(lines == std::vector<std::string>{"modbus-tcp 127.0.0.1:1502", "block-serial-1 /dev/pts/8",
                                          "block-serial-2 /dev/pts/9", "block-serial /dev/pts/7"});
  sim::Endpoints read;
  for (const auto& l : lines) {
    CHECK_FALSE(read.Complete());
    CHECK(read.Parse(l));
  }
  CHECK(read.Complete());
  CHECK(read.block_path == "/dev/pts/7");
  CHECK(read.BlockPaths() == e.block_paths);

  // A reader of one block sees the first block's path and its own lines only.
  sim::Endpoints one;
  CHECK(one.Parse("modbus-tcp 127.0.0.1:1502"));
  CHECK(one.Parse("block-serial /dev/pts/7"));
  CHECK(one.Complete());
  CHECK(one.BlockPaths() == std::vector<std::string>{"/dev/pts/7"});

  // A numbered block missing: not complete; indices out of range are not endpoint lines.
  sim::Endpoints gap;
  CHECK(gap.Parse("modbus-tcp 127.0.0.1:1502"));
  CHECK(gap.Parse("block-serial-2 /dev/pts/9"));
  CHECK(gap.Parse("block-serial /dev/pts/7"));
  CHECK_FALSE(gap.Complete());
  for (const char* bad : {"block-serial-0 /dev/pts/1", "block-serial-8 /dev/pts/1", "block-serial-x /dev/pts/1",
                          "block-serial- /dev/pts/1", "block-serial-1"})
    CHECK_FALSE(gap.Parse(bad));
}

TEST_CASE("simulator with two blocks: a line nobody reads loses its bytes, the other block's line loses none",
          "[sim][multiblock][pty]") {
  sim::SimOptions o;
  o.time_scale = 20;  // 2000 frames of 22 bytes per wall second and block: a pty's 18 KiB fill in half a second
  o.more_blocks.emplace_back();
  sim::Simulator s(o);
  REQUIRE(s.Start().ok());
  REQUIRE(s.BlockCount() == 2);
  const std::vector<std::string> paths = s.endpoints().BlockPaths();
  REQUIRE(paths.size() == 2);
  simtest::BlockReader first(paths[0]);  // block 1's pty is never opened
  const auto lost = [&](size_t i) {
    const auto v = s.Snapshot().server.block_bytes_lost_by_block;
    return i < v.size() ? v[i] : 0;
  };
  REQUIRE(simtest::WaitUntil(
      [&] {
        first.Pump();
        return lost(1) > 20000;
      },
      10s));
  const auto until = simtest::Clock::now() + 300ms;
  while (simtest::Clock::now() < until) first.Pump();
  CHECK(lost(0) == 0);
  CHECK(first.stats().samples_missing == 0);
  CHECK(first.frames().size() > 1000);
  const sim::SimSnapshot snap = s.Snapshot();
  REQUIRE(snap.blocks.size() == 2);
  CHECK(snap.server.block_bytes_lost == lost(1));
  CHECK(snap.blocks[1].frames_sent == Approx(snap.blocks[0].frames_sent).margin(100));  // both streamed alike
}
