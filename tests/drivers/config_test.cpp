// Options: defaults, YAML parsing, errors naming the file and the key.
#include <catch2/catch.hpp>

#include "standcal/config/section.hpp"
#include "standcal/drivers/modbus_turntable.hpp"
#include "standcal/drivers/serial_block.hpp"

using namespace standcal;
using namespace standcal::drivers;
using config::ConfigError;
using config::Section;

namespace {
TurntableOptions ParseTurntable(const std::string& yaml) {
  return TurntableOptions::FromYaml(Section::LoadString(yaml, "stand.yaml").Child("turntable"));
}
BlockOptions ParseBlock(const std::string& yaml) {
  return BlockOptions::FromYaml(Section::LoadString(yaml, "stand.yaml").Child("block"));
}
std::string TurntableError(const std::string& yaml) {
  try {
    ParseTurntable(yaml);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
std::string BlockError(const std::string& yaml) {
  try {
    ParseBlock(yaml);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("turntable defaults are valid and slow-controller friendly", "[config]") {
  TurntableOptions o;
  CHECK(o.Validate().ok());
  CHECK(o.response_timeout_s == 2.0);
  CHECK(o.byte_timeout_s == 0.5);
  CHECK_FALSE(o.rtu.rs485);
  auto parsed = ParseTurntable("turntable: {}\n");
  CHECK(parsed.transport == ModbusTransport::kTcp);
  CHECK(parsed.tcp.port == 502);
  CHECK(parsed.registers.alpha_actual.address == 6);
}

TEST_CASE("turntable YAML is parsed", "[config]") {
  auto o = ParseTurntable(R"(
turntable:
  transport: rtu
  rtu: {device: /dev/ttyS3, baud: 19200, parity: E, stop_bits: 2, slave_id: 7, rs485: true}
  response_timeout_s: 3.5
  byte_timeout_s: 0.2
  deadband_deg: 0.002
  retries: 4
  move_timeout_s: 60
  poll_interval_ms: 20
  reconnect: {initial_ms: 50, max_ms: 800, attempts: 9}
  registers:
    alpha_actual: {address: 20, type: float32, word_order: little, scale: 1, offset: -0.5}
    beta_actual: {address: 22, type: int16, scale: 100}
    command: {address: 30, codes: {move: 11, stop: 12}}
    status: {address: 31, bits: {homed: -1, limit: 9}}
    fault_code: {address: 32}
)");
  CHECK(o.transport == ModbusTransport::kRtu);
  CHECK(o.rtu.device == "/dev/ttyS3");
  CHECK(o.rtu.baud == 19200);
  CHECK(o.rtu.parity == 'E');
  CHECK(o.rtu.stop_bits == 2);
  CHECK(o.rtu.slave_id == 7);
  CHECK(o.rtu.rs485);
  CHECK(o.response_timeout_s == 3.5);
  CHECK(o.byte_timeout_s == 0.2);
  CHECK(o.deadband_deg == 0.002);
  CHECK(o.retries == 4);
  CHECK(o.poll_interval_ms == 20);
  CHECK(o.reconnect.attempts == 9);
  CHECK(o.reconnect.max_ms == 800);
  CHECK(o.registers.alpha_actual.address == 20);
  CHECK(o.registers.alpha_actual.type == RegType::kFloat32);
  CHECK(o.registers.alpha_actual.word_order == WordOrder::kLittle);
  CHECK(o.registers.alpha_actual.offset == -0.5);
  CHECK(o.registers.beta_actual.type == RegType::kInt16);
  CHECK(o.registers.command == 30);
  CHECK(o.registers.commands.move == 11);
  CHECK(o.registers.commands.enable == 1);  // untouched default
  CHECK(o.registers.status_bits.homed == -1);
  CHECK(o.registers.status_bits.limit == 9);
  CHECK(o.registers.fault_code == 32);
}

TEST_CASE("unknown turntable keys are rejected, naming file, key and allowed keys", "[config]") {
  auto e = TurntableError("turntable:\n  deadband: 0.1\n");
  CHECK_THAT(e,
             Catch::Contains("stand.yaml") && Catch::Contains("turntable.deadband") && Catch::Contains("deadband_deg"));
  e = TurntableError("turntable:\n  registers:\n    alpha_actual: {adress: 3}\n");
  CHECK_THAT(e, Catch::Contains("turntable.registers.alpha_actual.adress") && Catch::Contains("address"));
  e = TurntableError("turntable:\n  tcp: {hots: x}\n");
  CHECK_THAT(e, Catch::Contains("turntable.tcp.hots"));
}

TEST_CASE("wrong types and values are rejected with the allowed values", "[config]") {
  auto e = TurntableError("turntable:\n  retries: many\n");
  CHECK_THAT(e, Catch::Contains("stand.yaml") && Catch::Contains("turntable.retries") && Catch::Contains("integer"));
  e = TurntableError("turntable:\n  registers:\n    beta_target: {type: int64}\n");
  CHECK_THAT(e, Catch::Contains("turntable.registers.beta_target.type") &&
                    Catch::Contains("int16 | uint16 | int32 | uint32 | float32"));
  e = TurntableError("turntable:\n  registers:\n    beta_target: {word_order: middle}\n");
  CHECK_THAT(e, Catch::Contains("word_order") && Catch::Contains("big | little"));
  e = TurntableError("turntable:\n  transport: udp\n");
  CHECK_THAT(e, Catch::Contains("turntable.transport") && Catch::Contains("tcp | rtu"));
  e = TurntableError("turntable:\n  transport: rtu\n");
  CHECK_THAT(e, Catch::Contains("turntable.rtu.device") && Catch::Contains("required"));
  // The same for the turntable's strings (found with the block's, by fuzz_config).
  e = TurntableError("turntable:\n  tcp: {host: ''}\n");
  CHECK_THAT(e, Catch::Contains("turntable.tcp.host") && Catch::Contains("must not be empty"));
  e = TurntableError("turntable:\n  transport: rtu\n  rtu: {device: ''}\n");
  CHECK_THAT(e, Catch::Contains("turntable.rtu.device") && Catch::Contains("must not be empty"));
  e = TurntableError("turntable:\n  reconnect: {initial_ms: 500, max_ms: 100}\n");
  CHECK_THAT(e, Catch::Contains("turntable.reconnect.max_ms"));
  e = TurntableError("turntable:\n  rtu: {parity: X}\n");
  CHECK_THAT(e, Catch::Contains("turntable.rtu.parity") && Catch::Contains("N | E | O"));
  e = TurntableError("turntable:\n  deadband_deg: -1\n");
  CHECK_THAT(e, Catch::Contains("turntable.deadband_deg"));
}

TEST_CASE("overlapping registers in YAML: error names both fields and the file", "[config]") {
  auto e = TurntableError("turntable:\n  registers:\n    fault_code: {address: 8}\n");
  CHECK_THAT(e, Catch::Contains("stand.yaml") && Catch::Contains("turntable.registers") &&
                    Catch::Contains("beta_actual (8-9)") && Catch::Contains("fault_code (8)"));
}

TEST_CASE("block YAML is parsed and checked", "[config]") {
  auto o = ParseBlock("block:\n  serial: {device: /dev/pts/4, baud: 230400, parity: O}\n  unit: g\n  scale: 1.0e-7\n");
  CHECK(o.serial.device == "/dev/pts/4");
  CHECK(o.serial.baud == 230400);
  CHECK(o.serial.parity == 'O');
  CHECK(o.transport == TransportKind::kAuto);
  CHECK(o.unit == BlockUnit::kG);
  CHECK(o.scale == 1e-7);
  CHECK(o.Validate().ok());
  auto d = ParseBlock("block:\n  serial: {device: usb:0403:6001:A5XK3RJT, transport: libserialport}\n");
  CHECK(d.scale == 1e-6);
  CHECK(d.unit == BlockUnit::kMetresPerSecond2);
  CHECK(d.transport == TransportKind::kLibSerialPort);
  CHECK(ParseBlock("block:\n  serial: {device: /dev/x}\n  unit: counts\n").scale == 1.0);

  CHECK_THAT(BlockError("block:\n  serial: {device: /dev/x}\n  units: g\n"),
             Catch::Contains("stand.yaml") && Catch::Contains("block.units") && Catch::Contains("unit"));
  CHECK_THAT(BlockError("block:\n  serial: {device: /dev/x}\n  unit: mg\n"),
             Catch::Contains("block.unit") && Catch::Contains("m/s2 | g | counts"));
  CHECK_THAT(BlockError("block:\n  serial: {}\n"),
             Catch::Contains("block.serial.device") && Catch::Contains("required"));
  // Found by fuzz_config: an empty string was accepted, and Validate() refused it later.
  CHECK_THAT(BlockError("block:\n serial: {device: \"\" }\n  "),
             Catch::Contains("block.serial.device") && Catch::Contains("must not be empty"));
  CHECK_THAT(BlockError("block:\n  serial: {device: /dev/x, transport: serial}\n"),
             Catch::Contains("block.serial.transport") && Catch::Contains("auto | termios | libserialport"));
  CHECK_THAT(BlockError("block:\n  serial: {device: /dev/x, baud: 12345}\n"),
             Catch::Contains("block.serial.baud") && Catch::Contains("115200"));
  CHECK_THAT(BlockError("block:\n  serial: {device: 'usb:4:zz'}\n"),
             Catch::Contains("block.serial.device") && Catch::Contains("usb:VID:PID"));
  CHECK_THAT(BlockError("block:\n  serial: {device: /dev/x}\n  scale: fast\n"),
             Catch::Contains("block.scale") && Catch::Contains("number"));
  CHECK_THAT(BlockError("block:\n  serial: {device: /dev/x}\n  unit: counts\n  scale: 2\n"),
             Catch::Contains("block.scale"));
}
