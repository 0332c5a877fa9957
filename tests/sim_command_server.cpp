// The simulator's command-set server read in-process (CommandServer::Handle
// with a recording CommandPort): how it reads a description the other way
// round, its error replies and the request knobs; and the simulator options
// of the shipped device descriptions.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "standcal/config/section.hpp"
#include "standcal/drivers/stream_parser.hpp"
#include "standcal/sim/block.hpp"
#include "standcal/sim/command_server.hpp"
#include "standcal/sim/options.hpp"
#include "standcal/sim/stand.hpp"

using namespace standcal;

namespace {
const std::string kDevices = STANDCAL_DEVICES_DIR;

struct RecordingPort final : sim::CommandPort {
  Faults next;
  std::vector<uint16_t> commands;
  std::vector<std::pair<double, double>> moves;
  std::string reject;
  uint16_t status = sim::status_bits::kEnabled | sim::status_bits::kInPosition;
  Faults NextRequest() override {
    Faults f = next;
    next = {};
    return f;
  }
  std::string Command(uint16_t c) override {
    commands.push_back(c);
    return reject;
  }
  std::string Move(double a, double b) override {
    moves.emplace_back(a, b);
    return reject;
  }
  std::pair<double, double> Encoders() override { return {90.0, -0.0002}; }
  std::pair<uint16_t, uint16_t> Status() override { return {status, 2}; }
  bool RefuseConnections(bool* pending) override {
    *pending = false;
    return false;
  }
};

sim::CommandServerOptions Options(const std::string& file) {
  sim::CommandServerOptions o;
  o.enabled = true;
  o.set = drivers::CommandSet::FromYaml(config::Section::LoadFile(kDevices + "/" + file));
  return o;
}
std::string Reply(sim::CommandServer& s, const std::string& line) {
  const auto a = s.Handle(line);
  return a.reply ? a.bytes : "<none>";
}
}  // namespace

TEST_CASE("command server: the addressed set read the other way round", "[sim][command]") {
  RecordingPort port;
  sim::CommandServer server(Options("turntable-addressed-bam32.yaml"), port);
  CHECK(Reply(server, "@8ENA") == "@8\x06\r\n");
  CHECK(port.commands == std::vector<uint16_t>{sim::commands::kEnable});
  CHECK(Reply(server, "@8POS A40000000,B80000000") == "@8\x06\r\n");
  REQUIRE(port.moves.size() == 1);
  CHECK(port.moves[0].first == 90.0);
  CHECK(port.moves[0].second == 180.0);
  // An encoder just below 0 is the angle word just under a full turn: 2^32 (1 - 0.0002 / 360).
  CHECK(Reply(server, "@8POS R2") ==
        "@8\x06"
        "40000000,FFFFF6AE\r\n");
  CHECK(Reply(server, "@8STA") ==
        "@8\x06"
        "0005,02\r\n");
  CHECK(Reply(server, "@9STA") == "<none>");  // another station's request
  CHECK(Reply(server, "@8FLY") ==
        "@8\x15"
        "1\r\n");  // unknown command
  port.reject = "drive not enabled";
  CHECK(Reply(server, "@8POS A0,B0") ==
        "@8\x15"
        "1\r\n");  // not a move: the words have 8 digits
  CHECK(Reply(server, "@8POS A00000000,B00000000") ==
        "@8\x15"
        "3\r\n");
  port.reject.clear();
  port.next.drop = true;
  CHECK(Reply(server, "@8STA") == "<none>");
  port.next.refuse = true;
  CHECK(Reply(server, "@8STA") ==
        "@8\x15"
        "2\r\n");
  port.next.garble = true;
  const std::string g = Reply(server, "@8STA");
  CHECK(g.find('\xff') != std::string::npos);
  port.next.delay_ms = 40;
  CHECK(server.Handle("@8STA").delay_ms == 40);
  const auto st = server.Stats();
  CHECK(st.dropped == 1);
  CHECK(st.garbled == 1);
  CHECK(st.unknown_requests == 2);
  CHECK(st.error_replies == 4);
}

TEST_CASE("command server: SCPI tokens, decimal degrees and error texts", "[sim][command]") {
  RecordingPort port;
  sim::CommandServer server(Options("turntable-scpi-decimal.yaml"), port);
  CHECK(Reply(server, ":STAT?") == "ENA,INP;2\n");
  CHECK(Reply(server, ":POS?") == "90.00000,-0.00020\n");
  CHECK(Reply(server, ":POS:A 12.50000;:POS:B 270.25000;:MOVE;*OPC?") == "1\n");
  CHECK(port.moves.back() == std::pair<double, double>(12.5, 270.25));
  port.reject = "e-stop active";
  CHECK(Reply(server, ":EST:CLE;*OPC?") == "ERR 3,\"e-stop active\"\n");
  CHECK(port.commands.back() == sim::commands::kEstopReset);
  port.status = 0;
  port.reject.clear();
  CHECK(Reply(server, ":STAT?") == ";2\n");  // no flag set: an empty token list
}

TEST_CASE("simulator options: command:, block.format and what standsim cannot serve", "[sim][command]") {
  auto load = [](const std::string& yaml) {
    return sim::LoadSimOptions(config::Section::LoadString(yaml, "sim.yaml"));
  };
  const auto o = load("command: {description: " + kDevices + "/turntable-addressed-bam32.yaml, transport: pty}\n" +
                      "block: {format: " + kDevices + "/block-binary24-crc16modbus.yaml, scale: 2.0e-6}\n");
  CHECK(o.command.enabled);
  CHECK(o.command.Address() == 8);
  CHECK(o.block.format.name == "binary24-crc16modbus");
  auto error = [&](const std::string& yaml) {
    try {
      load(yaml);
    } catch (const config::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK_THAT(
      error("block: {format: " + kDevices + "/block-binary24-crc16modbus.yaml}\n"),
      Catch::Contains("block.scale 1e-06 too small for block.format binary24-crc16modbus") && Catch::Contains("int24"));
  CHECK_THAT(
      error("block: {format: {name: r, encoding: lines, regex: '(.*),(.*),(.*)', fields: {a1: 1, a2: 2, a3: 3}}}\n"),
      Catch::Contains("cannot be written"));
  CHECK_THAT(error("command: {description: " + kDevices + "/turntable-scpi-decimal.yaml, transport: pty, port: 5}\n"),
             Catch::Contains("key 'command.port': only for transport tcp"));
}

TEST_CASE("block stream: every shipped format is written as the parser reads it; corrupt_frames", "[sim][block]") {
  for (const char* f : {"block-standcal-22.yaml", "block-binary24-crc16modbus.yaml", "block-ascii-nmea-mg.yaml"}) {
    INFO(f);
    sim::BlockOptions b;
    b.format = drivers::BlockFormat::FromYaml(config::Section::LoadFile(kDevices + "/" + f));
    b.scale = std::string(f).find("ascii") != std::string::npos ? 9.80665e-3 : 2e-6;
    REQUIRE(b.Validate().empty());
    sim::TrueErrors e;
    sim::BlockStream stream(b, e, 1, 65530);
    std::vector<uint8_t> bytes(b.format.terminator.begin(), b.format.terminator.end());
    stream.Advance(0.5, 0, 0, bytes);
    stream.CorruptFrames(2);
    stream.Advance(1.0, 0, 0, bytes);
    drivers::StreamParser p(b.format);
    std::vector<drivers::StreamSample> out;
    p.Feed(bytes.data(), bytes.size(), out);
    CHECK(stream.stats().frames_sent == 100);
    CHECK(stream.stats().frames_corrupted == 2);
    CHECK(out.size() == 98);
    CHECK(p.stats().frames_bad_crc == 2);
    if (b.format.HasCounter()) CHECK(p.stats().samples_missing == 2);
    // The last sample: at rest at (0, 0), the reading is the truth model's.
    const auto& s = out.back();
    CHECK(std::abs(s.counts[2] * b.scale) == Approx(9.81).margin(0.2));
    CHECK(s.temperature_c == Approx(24).margin(0.1));
  }
}
