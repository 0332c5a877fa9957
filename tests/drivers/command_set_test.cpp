// Command-set descriptions: format converters, templates (both directions),
// the shipped descriptions, validation at load, and the `turntable:` keys of
// protocol command.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <string>

#include "standcal/config/section.hpp"
#include "standcal/drivers/command_set.hpp"
#include "standcal/drivers/command_template.hpp"
#include "standcal/drivers/turntable_options.hpp"
#include "standcal/drivers/value_converter.hpp"

using namespace standcal;
using namespace standcal::drivers;

namespace {
const std::string kDevices = STANDCAL_DEVICES_DIR;

ValueConverter Conv(const std::string& yaml) {
  return ValueConverter::FromYaml(config::Section::LoadString(yaml, "c.yaml"), "c");
}
double ScanValue(const ValueConverter& c, const std::string& text, char stop = 0, long* used = nullptr) {
  double v = NAN;
  std::string why;
  const long n = c.Scan(text, stop, &v, nullptr, &why);
  INFO(why);
  REQUIRE(n >= 0);
  if (used) *used = n;
  return v;
}
std::string LoadError(const std::function<void()>& f) {
  try {
    f();
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}
CommandSet LoadSet(const std::string& yaml) {
  return CommandSet::FromYaml(config::Section::LoadString(yaml, "set.yaml"));
}

const char* kMinimal = R"(name: m
converters:
  angle: {type: decimal, decimals: 4}
  status: {type: hex, digits: 4}
operations:
  move: {send: "MOV {alpha} {beta}", reply: "OK"}
  stop: {send: "STP", reply: "OK"}
  read_encoders: {send: "POS?", reply: "{alpha} {beta}"}
  read_status: {send: "STA?", reply: "{status}"}
)";
std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}
}  // namespace

TEST_CASE("scaled-binary angles: the manual's example words", "[command_set]") {
  // "@8<ack>528F,FE02": 16-bit words, degrees = word * 360 / 2^16.
  const ValueConverter u = Conv("{type: binary_angle, bits: 16}");
  CHECK(ScanValue(u, "528F") == Approx(0x528F * 360.0 / 65536).epsilon(1e-12));
  CHECK(ScanValue(u, "FE02") == Approx(65026 * 360.0 / 65536));
  const ValueConverter s = Conv("{type: binary_angle, bits: 16, signed: true}");
  CHECK(ScanValue(s, "FE02") == Approx((65026 - 65536) * 360.0 / 65536));  // -2.8 deg
  CHECK(*u.Format(90) == "4000");
  CHECK(*u.Format(360) == "0000");  // a full turn is the 0 word
  CHECK(*u.Format(-90) == "C000");  // modulo 360
  CHECK(*Conv("{type: binary_angle, bits: 32}").Format(180) == "80000000");
  CHECK(u.Resolution() == Approx(360.0 / 65536));
  CHECK(u.RangeProblem(0, 360).empty());
  CHECK(u.Scan("52G0", 0, nullptr, nullptr, nullptr) == -1);  // exactly 4 hex digits
  const ValueConverter d = Conv("{type: binary_angle, bits: 16, word: decimal, signed: true}");
  CHECK(*d.Format(-90) == "-16384");
  CHECK(ScanValue(d, "-16384") == Approx(-90));
}

TEST_CASE("decimal, fixed, integer and hex converters: writing, reading, ranges", "[command_set]") {
  const ValueConverter dec = Conv("{type: decimal, decimals: 3, plus_sign: true}");
  CHECK(*dec.Format(12.5) == "+12.500");
  long used = 0;
  CHECK(ScanValue(dec, " -1.25e1,", ',', &used) == -12.5);
  CHECK(used == 8);
  CHECK(ScanValue(dec, "+.5") == 0.5);
  CHECK(dec.Scan("abc", 0, nullptr, nullptr, nullptr) == -1);
  const ValueConverter fix = Conv("{type: fixed, decimals: 4, digits: 6}");
  CHECK(*fix.Format(1.25) == "012500");
  CHECK(ScanValue(fix, "125000") == 12.5);
  CHECK_THAT(fix.Format(1000).error().message, Catch::Contains("holds [0, 999999]"));
  CHECK_THAT(fix.RangeProblem(0, 360), Catch::Contains("cannot hold 360"));
  const ValueConverter hex = Conv("{type: hex, digits: 4, signed: true, scale: 100}");
  CHECK(*hex.Format(-1) == "FF9C");
  CHECK(ScanValue(hex, "FF9C") == -1);
  CHECK_THAT(hex.RangeProblem(0, 360), Catch::Contains("cannot hold 360") && Catch::Contains("[-32768, 32767]"));
  CHECK(Conv("{type: hex, digits: 4, scale: 100}").RangeProblem(0, 360).empty());  // unsigned: 36000 fits
  const ValueConverter in = Conv("{type: integer, scale: 10000}");
  CHECK(*in.Format(359.99996) == "3600000");  // rounds to the nearest count
  CHECK(in.Resolution() == 1e-4);
  CHECK_THAT(LoadError([] { Conv("{type: hex, signed: true}"); }), Catch::Contains("needs its width"));
  CHECK_THAT(LoadError([] { Conv("{type: decimal, digits: 3}"); }), Catch::Contains("key 'digits': unknown key"));
  CHECK_THAT(LoadError([] { Conv("{type: morse}"); }), Catch::Contains("decimal | fixed | integer | hex"));
}

TEST_CASE("status tokens: flags by name, ignored and unknown tokens", "[command_set]") {
  const ValueConverter t =
      Conv("{type: tokens, tokens: {enabled: ENA, moving: MOV, in_position: INP, fault: FLT}, ignore: [IDLE]}");
  CHECK(ScanValue(t, "ENA,MOV;0", ';') == 3);
  CHECK(ScanValue(t, "IDLE", 0) == 0);
  CHECK(ScanValue(t, "", 0) == 0);
  CHECK(ScanValue(t, " ENA , FLT ", 0) == 9);
  std::string why;
  CHECK(t.Scan("ENA,WARN", 0, nullptr, nullptr, &why) == -1);
  CHECK_THAT(why, Catch::Contains("'WARN' is not one of them"));
  CHECK(*t.Format(5) == "ENA,INP");
  CHECK_THAT(
      LoadError([] {
        LoadSet(Replace(kMinimal, "status: {type: hex, digits: 4}", "status: {type: tokens, tokens: {enabled: ENA}}"));
      }),
      Catch::Contains("key 'converters.status.tokens.moving'"));
  CHECK_THAT(LoadError([] { Conv("{type: tokens, tokens: {moving: A, fault: A}}"); }),
             Catch::Contains("also the token"));
}

TEST_CASE("templates write commands and read replies, the same template both ways", "[command_set]") {
  std::map<std::string, ValueConverter> convs = {{"angle", Conv("{type: binary_angle, bits: 16}")},
                                                 {"status", Conv("{type: hex, digits: 4}")}};
  convs["angle"].name = "angle";
  CommandTemplate t;
  std::string err;
  REQUIRE(CommandTemplate::Compile("@{address}\x06{alpha},{beta}", convs, t, &err));
  TemplateValues v;
  REQUIRE(
      t.Match("@8\x06"
              "528F,FE02",
              v, &err));
  CHECK(v.Get(TemplateValue::kAddress) == 8);
  CHECK(v.Get(TemplateValue::kAlpha) == Approx(0x528F * 360.0 / 65536));
  CHECK(v.Get(TemplateValue::kBeta) == Approx(357.1985).margin(1e-4));
  CHECK(*t.Format(v) ==
        "@8\x06"
        "528F,FE02");
  CHECK_FALSE(
      t.Match("@8\x06"
              "528F;FE02",
              v, &err));
  CHECK_THAT(err, Catch::Contains("at byte 8: expected ','"));
  CHECK_FALSE(
      t.Match("@8\x06"
              "528F,FE02X",
              v, &err));
  CHECK_THAT(err, Catch::Contains("unexpected 'X'"));
  CHECK(ShowBytes("@8\x06"
                  "1\r\n\xff") == "@8<ACK>1<CR><LF><0xFF>");
  CHECK_FALSE(CommandTemplate::Compile("{alpha}{beta}", convs, t, &err));
  CHECK_THAT(err, Catch::Contains("put a literal between them"));
  CHECK_FALSE(CommandTemplate::Compile("POS {gamma}", convs, t, &err));
  CHECK_THAT(err, Catch::Contains("unknown value {gamma}"));
  CHECK_FALSE(CommandTemplate::Compile("POS {alpha:deg}", convs, t, &err));
  CHECK_THAT(err, Catch::Contains("define converters.deg"));
  CHECK_FALSE(CommandTemplate::Compile("ERR {text:angle}", convs, t, &err));
  REQUIRE(CommandTemplate::Compile("{{literal}} {text}", convs, t, &err));
  REQUIRE(t.Match("{literal} any text", v, &err));
  CHECK(v.text == "any text");
}

TEST_CASE("the shipped command sets load and describe their stand", "[command_set]") {
  const CommandSet a = CommandSet::FromYaml(config::Section::LoadFile(kDevices + "/turntable-addressed-bam32.yaml"));
  CHECK(a.Validate().ok());
  CHECK(a.UsesAddress());
  CHECK(a.address == 8);
  CHECK(a.Has(CommandOp::kReadState));
  CHECK(a.StatusHasFlag("homed"));
  CHECK(a.TargetConverter()->Resolution() < 1e-7);
  const CommandSet s = CommandSet::FromYaml(config::Section::LoadFile(kDevices + "/turntable-scpi-decimal.yaml"));
  CHECK(s.Validate().ok());
  CHECK_FALSE(s.UsesAddress());
  CHECK(s.StatusHasFlag("enabled"));
  CHECK(s.errors.size() == 1);
  TemplateValues v;
  REQUIRE(s.errors[0].reply.Match("ERR -221,\"Settings conflict\"", v, nullptr));
  CHECK(v.Get(TemplateValue::kCode) == -221);
  CHECK(v.text == "Settings conflict");
}

TEST_CASE("bad command sets are refused with what is allowed", "[command_set]") {
  CHECK(LoadError([] { LoadSet(kMinimal); }).empty());
  CHECK_THAT(LoadError([] { LoadSet(Replace(kMinimal, "MOV {alpha} {beta}", "MOV {alpha}")); }),
             Catch::Contains("set.yaml: key 'operations.move'") && Catch::Contains("must send {beta}"));
  CHECK_THAT(LoadError([] { LoadSet(Replace(kMinimal, "reply: \"{alpha} {beta}\"", "reply: \"{alpha}\"")); }),
             Catch::Contains("key 'operations.read_encoders'") && Catch::Contains("must read {beta}"));
  CHECK_THAT(LoadError([] {
               LoadSet(Replace(kMinimal, "angle: {type: decimal, decimals: 4}",
                               "angle: {type: hex, digits: 4, signed: true, scale: 100}"));
             }),
             Catch::Contains("cannot hold 360") && Catch::Contains("targets are 0..360 degrees"));
  CHECK_THAT(LoadError([] { LoadSet(Replace(kMinimal, "status: {type: hex, digits: 4}", "status: {type: decimal}")); }),
             Catch::Contains("key 'operations.read_status.reply'") &&
                 Catch::Contains("{status} needs an integer, hex or tokens converter"));
  CHECK_THAT(LoadError([] { LoadSet(Replace(kMinimal, "  stop: {send: \"STP\", reply: \"OK\"}\n", "")); }),
             Catch::Contains("key 'operations'") && Catch::Contains("stop is required"));
  CHECK_THAT(LoadError([] { LoadSet(Replace(kMinimal, ", reply: \"OK\"}\n  stop", "}\n  stop")); }),
             Catch::Contains("key 'operations.move.reply'") && Catch::Contains("acknowledgement"));
  CHECK_THAT(LoadError([] { LoadSet(std::string(kMinimal) + "  jump: {send: J, reply: OK}\n"); }),
             Catch::Contains("key 'operations.jump': unknown operation"));
  CHECK_THAT(LoadError([] { LoadSet(std::string(kMinimal) + "errors: [{reply: \"E{alpha}\"}]\n"); }),
             Catch::Contains("key 'errors[1].reply': {alpha} is not read from an error"));
  CHECK_THAT(LoadError([] { LoadSet(std::string(kMinimal) + "status_bits: {moving: 3, fault: 3}\n"); }),
             Catch::Contains("status bits moving and fault are both bit 3"));
  CHECK_THAT(LoadError([] { LoadSet(Replace(kMinimal, "STP", "STP {status}")); }),
             Catch::Contains("{status} is read from replies, not sent"));
}

TEST_CASE("turntable: protocol command keys, Modbus keys refused, deadband vs converter resolution", "[command_set]") {
  auto load = [](const std::string& yaml) {
    return TurntableOptions::FromYaml(config::Section::LoadString(yaml, "cfg.yaml").Child("turntable"));
  };
  const std::string scpi = "turntable:\n  protocol: command\n  command:\n    description: " + kDevices +
                           "/turntable-scpi-decimal.yaml\n    tcp: {host: 10.0.0.5, port: 5025}\n";
  const TurntableOptions o = load(scpi);
  CHECK(o.protocol == TurntableProtocol::kCommand);
  CHECK(o.command.port == 5025);
  CHECK(o.command.Describe() == "command set scpi-decimal over tcp 10.0.0.5:5025");
  CHECK(o.Validate().ok());
  CHECK(o.Motion().deadband_deg == o.deadband_deg);
  const TurntableOptions s = load("turntable:\n  protocol: command\n  command:\n    description: " + kDevices +
                                  "/turntable-addressed-bam32.yaml\n    transport: serial\n    address: 3\n"
                                  "    serial: {device: /dev/ttyS1}\n");
  CHECK(s.command.Address() == 3);
  CHECK(s.command.serial.baud == 9600);
  CHECK(s.command.Describe() == "command set addressed-bam32 over serial /dev/ttyS1 9600 8N1, address 3");
  CHECK_THAT(LoadError([&] { load(scpi + "  registers: {}\n"); }),
             Catch::Contains("key 'turntable.registers': only for protocol modbus"));
  CHECK_THAT(LoadError([&] { load(scpi + "  deadband_deg: 0.000001\n"); }),
             Catch::Contains("key 'turntable.deadband_deg'") && Catch::Contains("resolution 1e-05"));
  CHECK_THAT(LoadError([&] { load("turntable:\n  command: {}\n"); }), Catch::Contains("only for protocol command"));
  CHECK_THAT(LoadError([&] { load("turntable:\n  protocol: command\n"); }), Catch::Contains("key 'turntable.command'"));
  CHECK_THAT(LoadError([&] { load(Replace(scpi, "tcp: {host: 10.0.0.5, port: 5025}", "tcp: {host: 10.0.0.5}")); }),
             Catch::Contains("key 'turntable.command.tcp.port': required"));
  // An inline description: a set that sends {address} needs one.
  const std::string inline_set = std::string(
                                     "turntable:\n  protocol: command\n  command:\n    tcp: {port: 1}\n"
                                     "    description:\n") +
                                 "      name: i\n      converters: {angle: {type: decimal}, status: {type: hex}}\n"
                                 "      prefix: {send: \"#{address}\"}\n      operations:\n"
                                 "        move: {send: \"M{alpha},{beta}\", reply: K}\n"
                                 "        stop: {send: S, reply: K}\n"
                                 "        read_encoders: {send: P, reply: \"{alpha},{beta}\"}\n"
                                 "        read_status: {send: T, reply: \"{status}\"}\n";
  CHECK_THAT(LoadError([&] { load(inline_set); }), Catch::Contains("key 'turntable.command.address': required"));
  CHECK(load(Replace(inline_set, "    tcp: {port: 1}\n", "    tcp: {port: 1}\n    address: 2\n")).command.Address() ==
        2);
}
