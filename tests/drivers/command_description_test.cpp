// Command-set descriptions of real controllers' shapes (docs/protocols.md
// §5): operations as sequences of exchanges, per-axis commands, replies of
// several lines, status flags over named bits, classified errors, an error
// queue, silent set commands, NR3 numbers — and the refusal at load of what
// can never work, each naming the file and the key.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "standcal/config/section.hpp"
#include "standcal/drivers/command_set.hpp"
#include "standcal/drivers/turntable_options.hpp"
#include "standcal/drivers/value_converter.hpp"

using namespace standcal;
using namespace standcal::drivers;

namespace {
const std::string kDevices = STANDCAL_DEVICES_DIR;

std::string LoadError(const std::function<void()>& f) {
  try {
    f();
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}
CommandSet Load(const std::string& yaml) { return CommandSet::FromYaml(config::Section::LoadString(yaml, "set.yaml")); }
std::string Refusal(const std::string& yaml) {
  const std::string e = LoadError([&] { Load(yaml); });
  INFO(yaml);
  CHECK_FALSE(e.empty());
  return e;
}
std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}
ValueConverter Conv(const std::string& yaml) {
  return ValueConverter::FromYaml(config::Section::LoadString(yaml, "c.yaml"), "c");
}

// The controller of the issue that started this: one axis per command,
// replies "OK" and "PA1=+123.45678", a status word with per-axis bits
// (bit 0/1 an axis moving, bit 2/3 an axis in position), errors "ER nn TEXT".
const char* kPerAxis = R"(name: per-axis
terminators: {send: "\r", reply: "\r\n"}
axes: {alpha: 1, beta: 2}
converters:
  angle: {type: decimal, decimals: 5, plus_sign: true}
  status: {type: hex, digits: 4}
  code: {type: integer, digits: 2}
status_flags:
  enabled: 4
  moving: any(0, 1)
  in_position: all(2, 3)
  fault: 5
operations:
  enable: {send: "EN", reply: "OK"}
  move: {each_axis: true, send: "MA {axis} {angle}", reply: "OK"}
  stop: {send: "ST", reply: "OK"}
  read_encoders: {each_axis: true, send: "PA {axis}", reply: "PA{axis}={angle}"}
  read_status: {send: "SW", reply: "SW={status}"}
errors:
  - reply: "ER {code} {text}"
    text: controller error
    class: refused
    codes: {5: {text: busy, class: transient}, 9: out of range, 99: {text: drive failure, class: fatal}}
)";
}  // namespace

TEST_CASE("per-axis commands: one template written for both axes, the reply's {axis} checked", "[command_set]") {
  const CommandSet s = Load(kPerAxis);
  const CommandOperation& move = s.op(CommandOp::kMove);
  REQUIRE(move.exchanges.size() == 2);
  CHECK(move.exchanges[0].send.text() == "MA 1 {alpha}");
  CHECK(move.exchanges[1].send.text() == "MA 2 {beta}");
  CHECK(move.exchanges[1].Where() == "operations.move (beta)");
  TemplateValues v;
  v.Set(TemplateValue::kAlpha, 123.45678);
  v.Set(TemplateValue::kBeta, 7.5);
  CHECK(*move.exchanges[0].send.Format(v) == "MA 1 +123.45678");
  CHECK(*move.exchanges[1].send.Format(v) == "MA 2 +7.50000");
  const CommandOperation& read = s.op(CommandOp::kReadEncoders);
  REQUIRE(read.exchanges.size() == 2);
  TemplateValues got;
  REQUIRE(read.exchanges[0].reply[0].Match("PA1=+123.45678", got, nullptr));
  CHECK(got.Get(TemplateValue::kAlpha) == Approx(123.45678));
  std::string why;
  CHECK_FALSE(read.exchanges[1].reply[0].Match("PA1=+123.45678", got, &why));  // beta's reply names axis 2
  CHECK_THAT(why, Catch::Contains("expected 'PA2='"));
  CHECK(s.StatusHasFlag("moving"));
  CHECK(s.StatusHasFlag("enabled"));
  CHECK_FALSE(s.StatusHasFlag("homed"));
  // Classes per code.
  REQUIRE(s.errors.size() == 1);
  CHECK(s.errors[0].ClassOf(5) == ErrorClass::kTransient);
  CHECK(s.errors[0].ClassOf(9) == ErrorClass::kRefused);
  CHECK(s.errors[0].ClassOf(99) == ErrorClass::kFatal);
  CHECK(s.errors[0].ClassOf(42) == ErrorClass::kRefused);
  CHECK(s.errors[0].TextOf(9) == "controller error code 9 (out of range)");
}

TEST_CASE("sequences, replies of several lines, silent commands, the error queue and *OPC?", "[command_set]") {
  const CommandSet s = Load(R"(name: seq
terminators: {send: "\n", reply: "\n"}
axes: {alpha: "1", beta: "2"}
converters:
  angle: {type: nr3, decimals: 8}
  flag: {type: integer}
status_flags:
  moving: any(alpha.mov.0, beta.mov.0)
operations:
  move:
    - {each_axis: true, send: ":POS{axis} {angle}", silent: true}
    - {send: ":MOVE", silent: true, check_errors: true}
    - {send: "*OPC?", reply: "1", await_motion: true, timeout_ms: 60000}
  stop: {send: ":STOP", silent: true}
  read_encoders: {send: "POS? 1 2", reply: ["1={alpha} ", "2={beta}"]}
  read_status: {send: "MOV? 1 2", reply: ["1={status.alpha.mov:flag} ", "2={status.beta.mov:flag}"]}
error_queue:
  send: "SYST:ERR?"
  reply: "{code},\"{text}\""
  codes: {-222: data out of range, 100: {text: busy, class: transient}, 10: {text: stopped, class: ignore}}
)");
  const CommandOperation& move = s.op(CommandOp::kMove);
  REQUIRE(move.exchanges.size() == 4);
  CHECK(move.exchanges[0].silent);
  CHECK(move.exchanges[2].check_errors);
  CHECK(move.exchanges[3].await_motion);
  CHECK(move.exchanges[3].timeout_ms == 60000);
  CHECK(move.AwaitsMotion());
  TemplateValues v;
  v.Set(TemplateValue::kAlpha, 123.456789);
  v.Set(TemplateValue::kBeta, 0.5);
  CHECK(*move.exchanges[0].send.Format(v) == ":POS1 +1.23456789E+02");
  CHECK(*move.exchanges[1].send.Format(v) == ":POS2 +5.00000000E-01");
  const auto& read = s.op(CommandOp::kReadEncoders).exchanges.at(0);
  REQUIRE(read.reply.size() == 2);
  TemplateValues a, b;
  REQUIRE(read.reply[0].Match("1=+1.23456789E+02 ", a, nullptr));
  REQUIRE(read.reply[1].Match("2=-5.00000000E-01", b, nullptr));
  CHECK(a.Get(TemplateValue::kAlpha) == Approx(123.456789).epsilon(1e-12));
  CHECK(b.Get(TemplateValue::kBeta) == -0.5);
  const auto words = s.op(CommandOp::kReadStatus).WordsRead();
  CHECK(words.count("alpha.mov") == 1);
  CHECK(words.count("beta.mov") == 1);
  REQUIRE(s.error_queue.present);
  CHECK(s.error_queue.empty_code == 0);
  CHECK(s.error_queue.ClassOf(-222) == ErrorClass::kRefused);
  CHECK(s.error_queue.ClassOf(100) == ErrorClass::kTransient);
  CHECK(s.error_queue.ClassOf(10) == ErrorClass::kIgnore);
  CHECK(s.error_queue.TextOf(-222) == "error queue code -222 (data out of range)");
}

TEST_CASE("NR3 numbers: written as SCPI does, read in every SCPI numeric form, NaN refused", "[command_set]") {
  const ValueConverter n = Conv("{type: nr3, decimals: 8}");
  CHECK(*n.Format(123.456789) == "+1.23456789E+02");
  CHECK(*n.Format(-0.25) == "-2.50000000E-01");
  CHECK(*n.Format(0) == "+0.00000000E+00");
  double v = 0;
  std::string why;
  CHECK(n.Scan("+1.23456789E+02", 0, &v, nullptr, &why) == 15);
  CHECK(v == Approx(123.456789).epsilon(1e-14));
  CHECK(n.Scan("-2.5e-1,", ',', &v, nullptr, &why) == 7);
  CHECK(v == -0.25);
  CHECK(n.Scan("42", 0, &v, nullptr, &why) == 2);  // NR1
  CHECK(v == 42);
  CHECK(n.Scan("9.91E+37", 0, &v, nullptr, &why) == -1);
  CHECK_THAT(why, Catch::Contains("NaN"));
  CHECK(n.Resolution() == Approx(1e-6));  // a step of 1e-8 of a value under 1000
  CHECK(n.RangeProblem(0, 360).empty());
  CHECK_THAT(n.Describe(), Catch::Contains("nr3, 8 mantissa decimals"));
  // The decimal converter reads NR3 too.
  CHECK(Conv("{type: decimal, decimals: 3}").Scan("+1.5E+01", 0, &v, nullptr, &why) == 8);
  CHECK(v == 15);
  CHECK_THAT(LoadError([] { Conv("{type: nr3, digits: 3}"); }), Catch::Contains("key 'digits': unknown key"));
}

TEST_CASE("tokens: several tokens for one flag, a token for no flag at all", "[command_set]") {
  const ValueConverter t = Conv("{type: tokens, tokens: {moving: BUSY, fault: [FF, FS]}, none: IDLE}");
  double v = -1;
  REQUIRE(t.Scan("IDLE", 0, &v, nullptr, nullptr) == 4);
  CHECK(v == 0);
  REQUIRE(t.Scan("FS", 0, &v, nullptr, nullptr) == 2);
  CHECK(v == 8);
  CHECK(*t.Format(0) == "IDLE");
  CHECK(*t.Format(2) == "BUSY");
  CHECK(*t.Format(8) == "FF");  // the first of a list is written
  CHECK_THAT(LoadError([] { Conv("{type: tokens, tokens: {moving: A, fault: [B, A]}}"); }),
             Catch::Contains("token 'A' is also the token of moving"));
  CHECK_THAT(LoadError([] { Conv("{type: tokens, tokens: {moving: A}, none: A}"); }),
             Catch::Contains("key 'none'") && Catch::Contains("also the token of moving"));
}

TEST_CASE("every shipped description loads, the new ones describe per-axis, multi-line and SCPI controllers",
          "[command_set]") {
  for (const char* f : {"turntable-addressed-bam32.yaml", "turntable-scpi-decimal.yaml", "turntable-zaber-ascii.yaml",
                        "turntable-pi-gcs.yaml", "turntable-scpi-nr3.yaml"}) {
    INFO(f);
    const CommandSet s = CommandSet::FromYaml(config::Section::LoadFile(kDevices + "/" + f));
    CHECK(s.Validate().ok());
    CHECK(s.StatusHasFlag("moving"));
  }
  const CommandSet zaber = CommandSet::FromYaml(config::Section::LoadFile(kDevices + "/turntable-zaber-ascii.yaml"));
  TemplateValues v;
  REQUIRE(zaber.op(CommandOp::kReadState).exchanges.at(1).reply[0].Match("@01 2 OK BUSY -- 1234567", v, nullptr));
  CHECK(v.Get(TemplateValue::kBeta) == Approx(123.4567));
  CHECK(zaber.status_flags[1]->Eval(v.words));  // moving: beta is BUSY
  TemplateValues idle;
  REQUIRE(zaber.op(CommandOp::kReadState).exchanges.at(1).reply[0].Match("@01 2 OK IDLE FS 1234567", idle, nullptr));
  CHECK_FALSE(zaber.status_flags[1]->Eval(idle.words));
  CHECK(zaber.status_flags[3]->Eval(idle.words));  // fault: stalled and stopped
  const CommandSet gcs = CommandSet::FromYaml(config::Section::LoadFile(kDevices + "/turntable-pi-gcs.yaml"));
  CHECK_FALSE(gcs.op(CommandOp::kReadStatus).exchanges.at(0).terminate);  // #5 goes without a terminator
  CHECK(gcs.error_queue.ClassOf(10) == ErrorClass::kIgnore);
  const CommandSet scpi = CommandSet::FromYaml(config::Section::LoadFile(kDevices + "/turntable-scpi-nr3.yaml"));
  CHECK(scpi.op(CommandOp::kMove).AwaitsMotion());
}

TEST_CASE("what can never work is refused at load, naming the file and the key", "[command_set]") {
  // A terminator or a CR inside a send template.
  CHECK_THAT(Refusal(Replace(kPerAxis, "\"MA {axis} {angle}\"", "\"MA {axis}\\r{angle}\"")),
             Catch::Contains("set.yaml: key 'operations.move.send'") && Catch::Contains("contains a CR"));
  CHECK_THAT(Refusal(Replace(kPerAxis, "\"EN\"", "\"EN\\nX\"")),
             Catch::Contains("key 'operations.enable.send'") && Catch::Contains("an LF"));
  CHECK_THAT(Refusal(Replace(Replace(kPerAxis, "send: \"\\r\"", "send: \";\""), "\"ST\"", "\"ST;ST\"")),
             Catch::Contains("key 'operations.stop.send'") && Catch::Contains("contains the send terminator ';'"));
  // A reply template holding the reply terminator can never match.
  CHECK_THAT(Refusal(Replace(kPerAxis, "reply: \"SW={status}\"", "reply: \"SW=\\r\\n{status}\"")),
             Catch::Contains("key 'operations.read_status.reply'") && Catch::Contains("can never match") &&
                 Catch::Contains("reply: [line 1, line 2]"));
  CHECK_THAT(Refusal(Replace(kPerAxis, "reply: \"ER {code} {text}\"", "reply: \"ER {code}\\r\\n{text}\"")),
             Catch::Contains("key 'errors[1].reply'") && Catch::Contains("reply terminator"));
  // A placeholder no reply fills: a flag on a word no status reply reads.
  CHECK_THAT(Refusal(Replace(kPerAxis, "moving: any(0, 1)", "moving: any(0, alpha.axis.1)")),
             Catch::Contains("key 'status_flags.moving'") && Catch::Contains("'alpha.axis'") &&
                 Catch::Contains("no reply of operations.read_status reads"));
  CHECK_THAT(Refusal(Replace(kPerAxis, "moving: any(0, 1)", "moving: any(0, gone)")),
             Catch::Contains("key 'status_flags.moving'") && Catch::Contains("unknown bit 'gone'"));
  // {axis} / {angle} outside an each_axis exchange; each_axis without axes.
  CHECK_THAT(Refusal(Replace(kPerAxis, "stop: {send: \"ST\"", "stop: {send: \"ST {axis}\"")),
             Catch::Contains("key 'operations.stop.send'") && Catch::Contains("each_axis: true"));
  CHECK_THAT(Refusal(Replace(kPerAxis, "axes: {alpha: 1, beta: 2}\n", "")),
             Catch::Contains("key 'operations.move.each_axis'") && Catch::Contains("needs axes:"));
  CHECK_THAT(Refusal(Replace(kPerAxis, "axes: {alpha: 1, beta: 2}", "axes: {alpha: 1, beta: 1}")),
             Catch::Contains("key 'axes.beta'") && Catch::Contains("the same as alpha"));
  // An operation the run needs is missing.
  CHECK_THAT(Refusal(Replace(kPerAxis, "  read_status: {send: \"SW\", reply: \"SW={status}\"}\n", "")),
             Catch::Contains("key 'operations'") && Catch::Contains("read_status is required"));
  CHECK_THAT(Refusal(Replace(kPerAxis, "  enable: {send: \"EN\", reply: \"OK\"}\n", "")),
             Catch::Contains("key 'status_flags.enabled'") && Catch::Contains("no operations.enable"));
  CHECK_THAT(Refusal(Replace(kPerAxis, "move: {each_axis: true, send: \"MA {axis} {angle}\"",
                             "move: {send: \"MA 1 {alpha}\"")),
             Catch::Contains("key 'operations.move'") && Catch::Contains("must send {beta}"));
  CHECK_THAT(Refusal(Replace(kPerAxis, "reply: \"PA{axis}={angle}\"", "reply: \"PA{axis}=\"")),
             Catch::Contains("key 'operations.read_encoders'") && Catch::Contains("must read {alpha}"));
  // Silent commands, the error queue, operation-complete waits.
  CHECK_THAT(
      Refusal(Replace(kPerAxis, "stop: {send: \"ST\", reply: \"OK\"}", "stop: {send: ST, reply: OK, silent: true}")),
      Catch::Contains("key 'operations.stop.reply'") && Catch::Contains("silent: true"));
  CHECK_THAT(Refusal(Replace(kPerAxis, "stop: {send: \"ST\", reply: \"OK\"}", "stop: {send: ST}")),
             Catch::Contains("key 'operations.stop.reply'") && Catch::Contains("silent: true"));
  CHECK_THAT(Refusal(Replace(kPerAxis, "stop: {send: \"ST\", reply: \"OK\"}",
                             "stop: {send: ST, silent: true, check_errors: true}")),
             Catch::Contains("key 'operations.stop.check_errors'") && Catch::Contains("needs error_queue"));
  CHECK_THAT(Refusal(Replace(kPerAxis, "stop: {send: \"ST\", reply: \"OK\"}",
                             "stop: {send: ST, reply: OK, await_motion: true, timeout_ms: 100}")),
             Catch::Contains("key 'operations.stop.await_motion'") && Catch::Contains("only a move or home"));
  CHECK_THAT(Refusal(Replace(kPerAxis, "move: {each_axis: true, send: \"MA {axis} {angle}\", reply: \"OK\"}",
                             "move: [{each_axis: true, send: \"MA {axis} {angle}\", reply: OK}, "
                             "{send: \"*OPC?\", reply: \"1\", await_motion: true}]")),
             Catch::Contains("key 'operations.move[2].timeout_ms'") && Catch::Contains("required with await_motion"));
  CHECK_THAT(Refusal(std::string(kPerAxis) + "error_queue: {send: \"ERR?\", reply: \"{text}\"}\n"),
             Catch::Contains("key 'error_queue.reply'") && Catch::Contains("must contain {code}"));
  CHECK_THAT(Refusal(Replace(kPerAxis, "class: refused", "class: maybe")),
             Catch::Contains("key 'errors[1].class'") && Catch::Contains("transient | refused | fatal | ignore"));
  CHECK_THAT(Refusal(Replace(kPerAxis, "status_flags:", "status_bits: {moving: 1}\nstatus_flags:")),
             Catch::Contains("key 'status_flags'") && Catch::Contains("not both"));
  CHECK_THAT(Refusal(Replace(kPerAxis, "reply: \"PA{axis}={angle}\"", "reply: []")),
             Catch::Contains("key 'operations.read_encoders.reply'") && Catch::Contains("an empty list"));
  CHECK_THAT(Refusal(Replace(kPerAxis, "reply: \"PA{axis}={angle}\"", "reply: [\"PA{axis}={angle}\", \"X\\r\\n\"]")),
             Catch::Contains("key 'operations.read_encoders.reply[2]'"));
}

TEST_CASE("a description file refused inside a config names the config key and the description's own key",
          "[command_set]") {
  const std::string e = LoadError([] {
    (void)TurntableOptions::FromYaml(config::Section::LoadString(
        std::string("protocol: command\ncommand:\n  tcp: {port: 4001}\n  description:\n") +
            [] {
              std::string inline_set;
              for (char c : Replace(kPerAxis, "\"EN\"", "\"EN\\rX\"")) {
                inline_set += c;
                if (c == '\n') inline_set += "    ";
              }
              return "    " + inline_set;
            }(),
        "run.yaml"));
  });
  CHECK_THAT(e, Catch::Contains("run.yaml: key 'command.description'") &&
                    Catch::Contains("key 'command.description.operations.enable.send'") &&
                    Catch::Contains("contains a CR"));
}

TEST_CASE("the worked examples of docs/protocols.md load as written", "[command_set]") {
  // Every ```yaml block of the document that is a command-set description.
  const std::string path = kDevices + "/../../docs/protocols.md";
  std::ifstream in(path);
  REQUIRE(in.good());
  std::stringstream all;
  all << in.rdbuf();
  const std::string doc = all.str();
  int loaded = 0;
  for (size_t at = doc.find("```yaml\n"); at != std::string::npos; at = doc.find("```yaml\n", at + 1)) {
    const size_t start = at + 8, end = doc.find("```", start);
    REQUIRE(end != std::string::npos);
    const std::string block = doc.substr(start, end - start);
    if (block.rfind("kind: turntable-command-set", 0) != 0) continue;
    INFO(block);
    const std::string e = LoadError([&] { Load(block); });
    CHECK(e.empty());
    ++loaded;
  }
  CHECK(loaded >= 3);  // the addressed positioner, the per-axis rate table, the SCPI positioner
}
