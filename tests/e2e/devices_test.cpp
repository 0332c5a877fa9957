// End-to-end runs of `standcal run` with devices described in YAML
// (docs/protocols.md §4-6): every shipped command-set stand and every shipped
// block format of config/devices/, served by standsim from the same
// descriptions (hardware.backend: simulated) over loopback TCP or a pty, and
// the shipped worked example config/command-stand.yaml; and `backend: real`
// against a standsim started apart, as independent devices. Each run is a
// full calibration on the coarse grid of the other e2e tests, whose every
// estimate must lie within its guaranteed bound of the simulator's truth.
#include <catch2/catch.hpp>

#include "e2e_util.hpp"
#include "standcal/drivers/register_map.hpp"
#include "standcal/hardware/hardware.hpp"
#include "standcal/settings/daemon_config.hpp"
#include "standcal/sim/standsim_process.hpp"
#include "standcal/store/run_store.hpp"

using namespace e2e;
using namespace standcal;

namespace {

const std::string kDevices = std::string(STANDCAL_SOURCE_DIR) + "/config/devices/";

// Every parameter: |estimate − truth| ≤ guaranteed_error. Returns the count.
int CheckEstimatesInsideBounds(const fs::path& run) {
  const YAML::Node report = YAML::LoadFile((run / "report.yaml").string());
  CHECK(report["metadata"]["state"].as<std::string>() == "completed");
  const YAML::Node params = report["parameters"];
  REQUIRE(params.size() == 18);
  for (const auto& p : params) {
    INFO(p["name"].as<std::string>());
    REQUIRE(p["truth"]);
    const double bound = p["guaranteed_error"].as<double>();
    CHECK(bound > 0);
    CHECK(std::abs(p["estimate"].as<double>() - p["truth"].as<double>()) <= bound);
  }
  return int(params.size());
}

// A full simulated run of `config`; returns the run directory (after checking exit 0).
fs::path RunOk(const fs::path& dir, const fs::path& config) {
  const pid_t pid = Spawn({"run", "--config", config.string(), "--data-dir", (dir / "data").string()}, dir / "log");
  const int code = WaitExit(pid, 120);
  INFO(ReadFile(dir / "log"));
  REQUIRE(code == 0);
  const fs::path run = RunDir(dir / "data");
  REQUIRE(!run.empty());
  return run;
}

// The run's events (run.sqlite) that contain `text`.
int EventsWith(const fs::path& run, const std::string& text) {
  auto store = store::RunStore::Open(run.string(), store::RunStore::Mode::kReadOnly);
  REQUIRE(store.ok());
  int n = 0;
  for (const auto& e : store->Events().value()) n += e.text.find(text) != std::string::npos;
  return n;
}

// The e2e tests' coarse grid, with 1 s settles and 4 s dwells (as the
// run-loop tests' short runs): a run of a few wall seconds.
void Short(YAML::Node& c) {
  c["run"]["settle_time_s"] = 1.0;
  c["run"]["dwell_s"] = 4.0;
}

void UseCommandStand(YAML::Node& c, const std::string& file) {
  c["turntable"]["protocol"] = "command";
  c["turntable"].remove("response_timeout_s");  // a Modbus timeout: a command set has its own
  c["turntable"]["command"]["description"] = kDevices + file;
}

// A whole run on the command-set stand `file`, served by standsim over TCP.
void CommandStandOverTcp(const std::string& file, const std::string& name) {
  const fs::path dir = TempDir("command-tcp");
  const fs::path config = WriteConfig(dir, [&](YAML::Node& c) {
    Short(c);
    UseCommandStand(c, file);
  });
  const fs::path run = RunOk(dir, config);
  // standsim served the configured description, and the driver spoke it.
  CHECK(ReadFile(run / "simulator.yaml").find(kDevices + file) != std::string::npos);
  CHECK(EventsWith(run, ": command-tcp 127.0.0.1:") == 1);
  CHECK(EventsWith(run, "connected: command set " + name + " over tcp 127.0.0.1:") == 1);
  CHECK(CheckEstimatesInsideBounds(run) == 18);
  fs::remove_all(dir);
}

// A whole run reading the block format `file` (Modbus stand); `scale` is the
// m/s² per count its channels need.
void BlockFormatRun(const std::string& file, const std::string& name, double scale) {
  const fs::path dir = TempDir("format");
  const fs::path config = WriteConfig(dir, [&](YAML::Node& c) {
    Short(c);
    c["block"]["format"] = kDevices + file;
    c["hardware"]["simulator"]["block"]["scale"] = scale;
  });
  const fs::path run = RunOk(dir, config);
  CHECK(ReadFile(run / "simulator.yaml").find(kDevices + file) != std::string::npos);
  if (name != "standcal-22") CHECK(EventsWith(run, "format " + name) == 1);  // the driver's description
  CHECK(CheckEstimatesInsideBounds(run) == 18);
  fs::remove_all(dir);
}

}  // namespace

TEST_CASE("simulated run, command set addressed-bam32 over TCP: every estimate within its bound",
          "[e2e][devices][long]") {
  CommandStandOverTcp("turntable-addressed-bam32.yaml", "addressed-bam32");
}

TEST_CASE("simulated run, command set scpi-decimal over TCP: every estimate within its bound", "[e2e][devices][long]") {
  CommandStandOverTcp("turntable-scpi-decimal.yaml", "scpi-decimal");
}

TEST_CASE("simulated run, command set zaber-ascii over TCP: every estimate within its bound", "[e2e][devices][long]") {
  CommandStandOverTcp("turntable-zaber-ascii.yaml", "zaber-ascii");
}

TEST_CASE("simulated run, command set pi-gcs over TCP: every estimate within its bound", "[e2e][devices][long]") {
  CommandStandOverTcp("turntable-pi-gcs.yaml", "pi-gcs");
}

TEST_CASE("simulated run, command set scpi-nr3 over TCP: every estimate within its bound", "[e2e][devices][long]") {
  CommandStandOverTcp("turntable-scpi-nr3.yaml", "scpi-nr3");
}

TEST_CASE("simulated run, command set pi-gcs on a pty: every estimate within its bound", "[e2e][devices][long]") {
  const fs::path dir = TempDir("command-gcs-pty");
  const std::string file = kDevices + "turntable-pi-gcs.yaml";
  const fs::path config = WriteConfig(dir, [&](YAML::Node& c) {
    Short(c);
    UseCommandStand(c, "turntable-pi-gcs.yaml");
    c["hardware"]["simulator"]["command"]["description"] = file;
    c["hardware"]["simulator"]["command"]["transport"] = "pty";
  });
  const fs::path run = RunOk(dir, config);
  CHECK(EventsWith(run, "connected: command set pi-gcs over serial /dev/pts/") == 1);
  CHECK(CheckEstimatesInsideBounds(run) == 18);
  fs::remove_all(dir);
}

TEST_CASE("simulated run, a command-set stand on a serial line (pty): every estimate within its bound",
          "[e2e][devices]") {
  const fs::path dir = TempDir("command-pty");
  const std::string file = kDevices + "turntable-scpi-decimal.yaml";
  const fs::path config = WriteConfig(dir, [&](YAML::Node& c) {
    Short(c);
    UseCommandStand(c, "turntable-scpi-decimal.yaml");
    c["hardware"]["simulator"]["command"]["description"] = file;
    c["hardware"]["simulator"]["command"]["transport"] = "pty";
  });
  const fs::path run = RunOk(dir, config);
  CHECK(EventsWith(run, ": command-serial /dev/pts/") == 1);
  CHECK(EventsWith(run, "connected: command set scpi-decimal over serial /dev/pts/") == 1);
  CHECK(CheckEstimatesInsideBounds(run) == 18);
  fs::remove_all(dir);
}

TEST_CASE("simulated run, block format file block-standcal-22.yaml: every estimate within its bound",
          "[e2e][devices][long]") {
  BlockFormatRun("block-standcal-22.yaml", "standcal-22", 1e-6);
}

TEST_CASE("simulated run, block format binary24-crc16modbus: every estimate within its bound", "[e2e][devices][long]") {
  BlockFormatRun("block-binary24-crc16modbus.yaml", "binary24-crc16modbus", 2e-6);
}

TEST_CASE("simulated run, block format ascii-nmea-mg (lines, no counter): every estimate within its bound",
          "[e2e][devices][long]") {
  BlockFormatRun("block-ascii-nmea-mg.yaml", "ascii-nmea-mg", 9.80665e-3);
}

TEST_CASE("the shipped example config/command-stand.yaml runs: every estimate within its bound",
          "[e2e][devices][long]") {
  const fs::path dir = TempDir("command-stand");
  // The example as shipped, on the coarse grid, next to a copy of
  // config/devices/ (its description paths are relative to its folder).
  YAML::Node c = YAML::LoadFile(std::string(STANDCAL_SOURCE_DIR) + "/config/command-stand.yaml");
  c["grid"]["alpha"] = std::vector<double>{0, 360, 10};
  c["grid"]["beta"] = std::vector<double>{0, 360, 10};
  Short(c);
  fs::copy(kDevices, dir / "devices", fs::copy_options::recursive);
  const fs::path config = dir / "command-stand.yaml";
  {
    YAML::Emitter out;
    out << c;
    std::ofstream(config) << out.c_str() << "\n";
  }
  const fs::path run = RunOk(dir, config);
  const std::string sim = ReadFile(run / "simulator.yaml");
  CHECK(sim.find((dir / "devices" / "turntable-addressed-bam32.yaml").string()) != std::string::npos);
  CHECK(sim.find((dir / "devices" / "block-binary24-crc16modbus.yaml").string()) != std::string::npos);
  CHECK(CheckEstimatesInsideBounds(run) == 18);
  fs::remove_all(dir);
}

TEST_CASE("backend real: the hardware factory builds the described drivers for external endpoints", "[e2e][devices]") {
  // standsim started apart, as an independent stand and block would be:
  // a command set on TCP, the 24-bit format on a pty.
  const fs::path dir = TempDir("real-backend");
  {
    std::ofstream(dir / "standsim.yaml") << "time_scale: 20\nseed: 4\nmodbus: {transport: tcp, port: 0}\n"
                                         << "command: {description: " << kDevices
                                         << "turntable-addressed-bam32.yaml, transport: tcp}\n"
                                         << "block: {scale: 2.0e-6, format: " << kDevices
                                         << "block-binary24-crc16modbus.yaml}\n";
  }
  sim::StandsimProcess standsim;
  const Status started = standsim.Start(STANDSIM_BINARY, {"--config", (dir / "standsim.yaml").string()}, 15);
  INFO((started.ok() ? std::string() : started.error().message));
  REQUIRE(started.ok());
  const sim::Endpoints& e = standsim.endpoints();
  REQUIRE(e.command_tcp_port > 0);
  const fs::path config = WriteConfig(dir, [&](YAML::Node& c) {
    c["hardware"] = YAML::Node(YAML::NodeType::Map);
    c["hardware"]["backend"] = "real";
    c["turntable"]["protocol"] = "command";
    c["turntable"].remove("response_timeout_s");
    c["turntable"]["command"]["description"] = kDevices + "turntable-addressed-bam32.yaml";
    c["turntable"]["command"]["tcp"]["host"] = e.command_host;
    c["turntable"]["command"]["tcp"]["port"] = e.command_tcp_port;
    c["block"]["format"] = kDevices + "block-binary24-crc16modbus.yaml";
    c["block"]["serial"]["device"] = e.block_path;
    c["block"]["serial"]["transport"] = "termios";  // libserialport cannot open ptys
    c["block"]["scale"] = 2.0e-6;
    c["block"]["sample_rate_hz"] = 100;
  });
  const settings::DaemonConfig cfg = settings::LoadDaemonConfig(config.string());
  auto hw = hardware::MakeHardware(cfg, dir.string());
  REQUIRE(hw.ok());
  CHECK_THAT(hw->turntable->Describe(), Catch::Contains("command set addressed-bam32"));
  CHECK_THAT(hw->block->Describe(), Catch::Contains("binary24-crc16modbus"));
  const Status connected = run::ConnectHardware(hw.value());
  INFO((connected.ok() ? std::string() : connected.error().message));
  REQUIRE(connected.ok());
  auto moved = hw->turntable->MoveTo({90, 45});
  INFO((moved.ok() ? std::string() : moved.error().message));
  REQUIRE(moved.ok());
  CHECK(std::abs(drivers::AngleErrorDeg(moved->reached.angles.alpha_deg, 90)) <= cfg.turntable.deadband_deg);
  CHECK(std::abs(drivers::AngleErrorDeg(moved->reached.angles.beta_deg, 45)) <= cfg.turntable.deadband_deg);
  // The block's frames arrive intact and read as about 1 g.
  std::vector<drivers::BlockSample> samples;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (samples.size() < 200 && std::chrono::steady_clock::now() < deadline)
    REQUIRE(hw->block->Poll(samples, std::chrono::milliseconds(100)).ok());
  REQUIRE(samples.size() >= 200);
  const auto& r = samples.back().reading;
  CHECK(std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) == Approx(9.81).margin(0.2));
  CHECK(hw->block->Stats().frames_bad_crc == 0);
  CHECK(hw->block->Stats().frames_ok >= samples.size());
  hw->block->Close();
  fs::remove_all(dir);
}

TEST_CASE("backend real: a full calibration on described devices started apart, every estimate within its bound",
          "[e2e][devices]") {
  // standsim as an independent stand and block: the SCPI-style command set on
  // TCP, NMEA-style lines (no counter) on a pty, 100x faster than real time.
  // standcal knows only their endpoints and descriptions (backend real), so
  // the run is configured as for a stand and block that fast: times / 100,
  // the block's rate and the trend limit per second x 100.
  const fs::path dir = TempDir("real-run");
  const std::string stand = kDevices + "turntable-scpi-decimal.yaml", lines = kDevices + "block-ascii-nmea-mg.yaml";
  {
    std::ofstream(dir / "standsim.yaml") << "time_scale: 100\nseed: 7\nmodbus: {transport: tcp, port: 0}\n"
                                         << "command: {description: " << stand << ", transport: tcp}\n"
                                         << "block:\n  scale: 9.80665e-3\n  format: " << lines << "\n"
                                         << "  drift: [1.0e-9, -1.0e-9, 1.0e-9]\n"
                                         << "  warmup: {amplitude: [2.0e-3, -1.5e-3, 3.0e-3], tau_s: 2.0}\n";
  }
  sim::StandsimProcess standsim;
  const Status started =
      standsim.Start(STANDSIM_BINARY,
                     {"--config", (dir / "standsim.yaml").string(), "--truth-out", (dir / "truth.yaml").string()}, 15);
  INFO((started.ok() ? std::string() : started.error().message));
  REQUIRE(started.ok());
  const sim::Endpoints& e = standsim.endpoints();
  REQUIRE(e.command_tcp_port > 0);
  const fs::path config = WriteConfig(dir, [&](YAML::Node& c) {
    c["hardware"] = YAML::Node(YAML::NodeType::Map);
    c["hardware"]["backend"] = "real";
    c["run"]["settle_time_s"] = 0.01;
    c["run"]["settle_timeout_s"] = 2.0;
    c["run"]["dwell_s"] = 0.06;                 // 600 samples
    c["run"]["angle_read_interval_s"] = 0.006;  // 10 reads, 5 needed: margin for a slow host
    c["checks"]["accel_trend_max"] = 2.0e-3;
    c["turntable"] = YAML::Node(YAML::NodeType::Map);
    c["turntable"]["protocol"] = "command";
    c["turntable"]["deadband_deg"] = 0.002;
    c["turntable"]["poll_interval_ms"] = 2;
    c["turntable"]["command"]["description"] = stand;
    c["turntable"]["command"]["tcp"]["host"] = e.command_host;
    c["turntable"]["command"]["tcp"]["port"] = e.command_tcp_port;
    c["block"]["format"] = lines;
    c["block"]["serial"]["device"] = e.block_path;
    c["block"]["serial"]["transport"] = "termios";  // libserialport cannot open ptys
    c["block"]["scale"] = 9.80665e-3;
    c["block"]["sample_rate_hz"] = 10000;
  });
  const fs::path run = RunOk(dir, config);
  CHECK(EventsWith(run, "connected: command set scpi-decimal over tcp 127.0.0.1:") == 1);
  CHECK(EventsWith(run, "format ascii-nmea-mg") == 1);
  // The report has no truth for real hardware: compare with standsim's.
  const YAML::Node truth = YAML::LoadFile((dir / "truth.yaml").string())["targets"]["A1"];
  const YAML::Node report = YAML::LoadFile((run / "report.yaml").string());
  CHECK(report["metadata"]["state"].as<std::string>() == "completed");
  REQUIRE(report["parameters"].size() == 18);
  for (const auto& p : report["parameters"]) {
    const std::string name = p["name"].as<std::string>();
    INFO(name);
    REQUIRE(truth[name]);
    CHECK(std::abs(p["estimate"].as<double>() - truth[name].as<double>()) <= p["guaranteed_error"].as<double>());
  }
  fs::remove_all(dir);
}
