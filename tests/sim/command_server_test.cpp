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
  std::array<AxisState, 2> axes{AxisState{false, true}, AxisState{false, true}};
  int refuse_moves = 0;
  Faults NextRequest() override {
    Faults f = next;
    next = {};
    return f;
  }
  std::array<AxisState, 2> Axes() override { return axes; }
  std::pair<double, double> Targets() override { return moves.empty() ? Encoders() : moves.back(); }
  bool RefuseMove() override { return refuse_moves > 0 && refuse_moves-- > 0; }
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
sim::CommandServerOptions InlineOptions(const std::string& yaml) {
  sim::CommandServerOptions o;
  o.enabled = true;
  o.set = drivers::CommandSet::FromYaml(config::Section::LoadString(yaml, "inline.yaml"));
  return o;
}
// The issue's controller: per-axis commands, a status word with per-axis
// bits (0/1 an axis moving, 2/3 in position), errors "ER nn TEXT". The bits
// name their axis, so the simulator can write them per axis.
const char* kPerAxis = R"(name: per-axis
terminators: {send: "\r", reply: "\r\n"}
axes: {alpha: 1, beta: 2}
converters:
  angle: {type: decimal, decimals: 5, plus_sign: true}
  status: {type: hex, digits: 4}
  code: {type: integer, digits: 2}
bits:
  a_moving: {bit: 0, axis: alpha}
  b_moving: {bit: 1, axis: beta}
  a_in_position: {bit: 2, axis: alpha}
  b_in_position: {bit: 3, axis: beta}
status_flags:
  enabled: 4
  moving: any(a_moving, b_moving)
  in_position: all(a_in_position, b_in_position)
operations:
  enable: {send: "EN", reply: "OK"}
  move: {each_axis: true, send: "MA {axis} {angle}", reply: "OK"}
  stop: {send: "ST", reply: "OK"}
  read_encoders: {each_axis: true, send: "PA {axis}", reply: "PA{axis}={angle}"}
  read_status: {send: "SW", reply: "SW={status}"}
errors:
  - reply: "ER {code} {text}"
    codes: {5: {text: busy, class: transient}, 9: {text: out of range, class: refused}, 99: {text: drive, class: fatal}}
)";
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

TEST_CASE("block stream: every shipped format is written as the parser reads it, corrupt_frames", "[sim][block]") {
  for (const char* f : {"block-standcal-22.yaml", "block-binary24-crc16modbus.yaml", "block-ascii-nmea-mg.yaml"}) {
    INFO(f);
    sim::BlockOptions b;
    b.format = drivers::BlockFormat::FromYaml(config::Section::LoadFile(kDevices + "/" + f));
    b.scale = std::string(f).find("ascii") != std::string::npos ? 9.80665e-3 : 2e-6;
    REQUIRE(b.Validate().ok());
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

TEST_CASE("command server: per-axis moves and replies, status bits per axis, errors by class", "[sim][command]") {
  RecordingPort port;
  sim::CommandServer server(InlineOptions(kPerAxis), port);
  CHECK(Reply(server, "PA 1") == "PA1=+90.00000\r\n");
  CHECK(Reply(server, "PA 2") == "PA2=-0.00020\r\n");
  // Each axis's command starts that axis (the other keeps its target).
  CHECK(Reply(server, "MA 1 +12.50000") == "OK\r\n");
  REQUIRE(port.moves.size() == 1);
  CHECK(port.moves[0] == std::pair<double, double>(12.5, -0.0002));
  CHECK(Reply(server, "MA 2 +30.00000") == "OK\r\n");
  REQUIRE(port.moves.size() == 2);
  CHECK(port.moves[1] == std::pair<double, double>(12.5, 30.0));
  // Alpha arrived, beta still turning: moving (bit 1) and alpha in position (bit 2).
  port.status = sim::status_bits::kEnabled | sim::status_bits::kMoving;
  port.axes = {sim::CommandPort::AxisState{false, true}, sim::CommandPort::AxisState{true, false}};
  CHECK(Reply(server, "SW") == "SW=0016\r\n");
  port.status = sim::status_bits::kEnabled | sim::status_bits::kInPosition;
  port.axes = {sim::CommandPort::AxisState{false, true}, sim::CommandPort::AxisState{false, true}};
  CHECK(Reply(server, "SW") == "SW=001C\r\n");
  // Errors by class: the code of that class in the description.
  port.refuse_moves = 1;
  CHECK(Reply(server, "MA 1 +1.00000") == "ER 09 move refused (simulator knob refuse_moves)\r\n");
  CHECK(port.moves.size() == 2);  // refused: the stand did not move
  port.next.refuse = true;
  CHECK(Reply(server, "PA 1") == "ER 05 busy (simulator knob exception_replies)\r\n");
  port.next.fatal = true;
  CHECK(Reply(server, "ST") == "ER 99 fatal (simulator knob fatal_replies)\r\n");
  CHECK(port.commands.empty());  // not carried out
}

TEST_CASE("command server: SCPI silence, the error queue, *OPC? held until the axes stopped, NR3", "[sim][command]") {
  RecordingPort port;
  sim::CommandServer server(Options("turntable-scpi-nr3.yaml"), port);
  CHECK(Reply(server, "SYST:ERR?") == "0,\"No error\"\n");
  CHECK(Reply(server, ":POS1:ANGL +1.25000000E+01") == "<none>");  // a set command: silence
  CHECK(Reply(server, ":POS2:ANGL +2.70250000E+02") == "<none>");
  CHECK(port.moves.empty());  // targets only
  CHECK(Reply(server, ":POS:MOVE") == "<none>");
  REQUIRE(port.moves.size() == 1);
  CHECK(port.moves[0] == std::pair<double, double>(12.5, 270.25));
  port.status = sim::status_bits::kEnabled | sim::status_bits::kMoving;
  const auto opc = server.Handle("*OPC?");
  CHECK(opc.reply);
  CHECK(opc.after_motion);  // held by the wire loop until the axes are at rest
  CHECK(opc.bytes == "1\n");
  CHECK_FALSE(server.AtRest());
  port.status = sim::status_bits::kEnabled | sim::status_bits::kInPosition;
  CHECK(server.AtRest());
  CHECK(Reply(server, ":POS1:ANGL?") == "+9.00000000E+01\n");
  // A refused move waits in the error queue, with the class's code.
  port.refuse_moves = 1;
  CHECK(Reply(server, ":POS:MOVE") == "<none>");
  CHECK(port.moves.size() == 1);
  CHECK(Reply(server, "SYST:ERR?") == "-222,\"move refused (simulator knob refuse_moves)\"\n");
  CHECK(Reply(server, "SYST:ERR?") == "0,\"No error\"\n");
  port.next.refuse = true;  // busy: the transient code
  CHECK(Reply(server, ":POS:MOVE") == "<none>");
  CHECK(Reply(server, "SYST:ERR?") == "100,\"busy (simulator knob exception_replies)\"\n");
  CHECK(Reply(server, ":NONSENSE") == "<none>");
  CHECK(Reply(server, "SYST:ERR?") == "-222,\"unknown command\"\n");
  // The status words: bits 8-11 per axis, the output state.
  port.status = sim::status_bits::kEnabled | sim::status_bits::kMoving;
  port.axes = {sim::CommandPort::AxisState{true, false}, sim::CommandPort::AxisState{false, true}};
  CHECK(Reply(server, ":STAT:OPER:COND?") == std::to_string(256 + 2048) + "\n");
  CHECK(Reply(server, ":OUTP?") == "1\n");
  CHECK(server.Stats().queued_errors == 3);
}

TEST_CASE("command server: PI GCS multi-line replies and the unterminated #5", "[sim][command]") {
  RecordingPort port;
  sim::CommandServer server(Options("turntable-pi-gcs.yaml"), port);
  CHECK(Reply(server, "POS? 1 2") == "1=90.000000 \n2=-0.000200\n");
  port.status = sim::status_bits::kEnabled | sim::status_bits::kMoving;
  port.axes = {sim::CommandPort::AxisState{false, true}, sim::CommandPort::AxisState{true, false}};
  CHECK(Reply(server, "\x05") == "2\n");  // the second axis in motion
  CHECK(Reply(server, "ONT? 1 2") == "1=1 \n2=0\n");
  CHECK(Reply(server, "SVO? 1 2") == "1=1 \n2=1\n");
  CHECK(Reply(server, "MOV 1 10.000000") == "<none>");
  CHECK(Reply(server, "MOV 2 20.000000") == "<none>");
  REQUIRE(port.moves.size() == 2);
  CHECK(port.moves[1] == std::pair<double, double>(10, 20));
  CHECK(Reply(server, "ERR?") == "0\n");
}

TEST_CASE("command server: Zaber ASCII per-axis status in every reply, rejections inline", "[sim][command]") {
  RecordingPort port;
  sim::CommandServer server(Options("turntable-zaber-ascii.yaml"), port);
  port.status = sim::status_bits::kEnabled | sim::status_bits::kMoving;
  port.axes = {sim::CommandPort::AxisState{true, false}, sim::CommandPort::AxisState{false, true}};
  CHECK(Reply(server, "/1 1 get pos") == "@01 1 OK BUSY -- 900000\r\n");
  CHECK(Reply(server, "/1 2 get pos") == "@01 2 OK IDLE -- -2\r\n");
  CHECK(Reply(server, "/2 1 get pos") == "<none>");  // another device on the daisy chain
  port.next.refuse = true;
  CHECK(Reply(server, "/1 1 move abs 100000") == "@01 0 RJ IDLE -- AGAIN\r\n");
  CHECK(port.moves.empty());
  CHECK(Reply(server, "/1 1 move abs 100000") == "@01 1 OK IDLE -- 0\r\n");
  REQUIRE(port.moves.size() == 1);
  CHECK(port.moves[0].first == 10.0);
  port.reject = "drive not enabled";
  CHECK(Reply(server, "/1 2 move abs 100000") == "@01 0 RJ IDLE -- drive not enabled\r\n");
}
