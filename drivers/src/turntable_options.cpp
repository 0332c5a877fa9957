#include "standcal/drivers/turntable_options.hpp"

#include <cmath>

#include "number_text.hpp"
#include "standcal/config/section.hpp"

namespace standcal::drivers {

namespace {
std::string Num(double v) { return detail::ShortText(v, 6); }
// Keys of `turntable:` that only Modbus has.
constexpr const char* kModbusOnly[] = {"transport", "tcp", "rtu", "registers", "response_timeout_s", "byte_timeout_s"};
}  // namespace

const char* ToString(TurntableProtocol p) { return p == TurntableProtocol::kCommand ? "command" : "modbus"; }

Status CommandOptions::Validate() const {
  if (Status v = set.Validate(); !v)
    return InvalidArgument("turntable.command.description (" + set.source + "): " + v.error().message);
  if (set.UsesAddress() && Address() < 0)
    return InvalidArgument("turntable.command.address is required: the command set " + set.name + " sends {address}");
  if (transport == Transport::kTcp) {
    if (host.empty()) return InvalidArgument("turntable.command.tcp.host is empty");
    if (port < 1 || port > 65535) return InvalidArgument("turntable.command.tcp.port must be 1..65535");
  } else {
    if (serial.device.empty())
      return InvalidArgument("turntable.command.serial.device is required for transport serial");
    if (Status v = serial.Validate(); !v) return InvalidArgument("turntable.command.serial: " + v.error().message);
  }
  return OkStatus();
}

std::string CommandOptions::Describe() const {
  std::string s = "command set " + set.name + " over " +
                  (transport == Transport::kTcp ? "tcp " + host + ":" + std::to_string(port)
                                                : "serial " + serial.device + " " + serial.Framing());
  if (Address() >= 0) s += ", address " + std::to_string(Address());
  return s;
}

MotionOptions TurntableOptions::Motion() const {
  MotionOptions m;
  m.deadband_deg = deadband_deg;
  m.retries = retries;
  m.move_timeout_s = move_timeout_s;
  m.command_timeout_s = command_timeout_s;
  m.poll_interval_ms = poll_interval_ms;
  m.move_start_grace_ms = move_start_grace_ms;
  m.max_poll_errors = max_poll_errors;
  return m;
}

Status TurntableOptions::Validate() const {
  if (protocol == TurntableProtocol::kCommand) {
    if (Status v = command.Validate(); !v) return v;
  } else if (transport == ModbusTransport::kTcp) {
    if (tcp.host.empty()) return InvalidArgument("turntable.tcp.host is empty");
    if (tcp.port < 1 || tcp.port > 65535) return InvalidArgument("turntable.tcp.port must be 1..65535");
    if (tcp.unit_id < 0 || tcp.unit_id > 255) return InvalidArgument("turntable.tcp.unit_id must be 0..255");
  } else {
    if (rtu.device.empty()) return InvalidArgument("turntable.rtu.device is required for transport rtu");
    if (rtu.baud <= 0) return InvalidArgument("turntable.rtu.baud must be > 0");
    if (rtu.parity != 'N' && rtu.parity != 'E' && rtu.parity != 'O')
      return InvalidArgument("turntable.rtu.parity must be N, E or O");
    if (rtu.data_bits < 5 || rtu.data_bits > 8) return InvalidArgument("turntable.rtu.data_bits must be 5..8");
    if (rtu.stop_bits != 1 && rtu.stop_bits != 2) return InvalidArgument("turntable.rtu.stop_bits must be 1 or 2");
    if (rtu.slave_id < 1 || rtu.slave_id > 247) return InvalidArgument("turntable.rtu.slave_id must be 1..247");
  }
  if (!(response_timeout_s > 0) || response_timeout_s > 3600)
    return InvalidArgument("turntable.response_timeout_s must be in (0, 3600]");
  if (!(byte_timeout_s > 0) || byte_timeout_s > 3600)
    return InvalidArgument("turntable.byte_timeout_s must be in (0, 3600]");
  if (!(deadband_deg > 0) || deadband_deg >= 180) return InvalidArgument("turntable.deadband_deg must be in (0, 180)");
  if (retries < 0) return InvalidArgument("turntable.retries must be >= 0");
  if (!(move_timeout_s > 0)) return InvalidArgument("turntable.move_timeout_s must be > 0");
  if (!(command_timeout_s > 0)) return InvalidArgument("turntable.command_timeout_s must be > 0");
  if (poll_interval_ms < 1) return InvalidArgument("turntable.poll_interval_ms must be >= 1");
  if (move_start_grace_ms < 0) return InvalidArgument("turntable.move_start_grace_ms must be >= 0");
  if (max_poll_errors < 0) return InvalidArgument("turntable.max_poll_errors must be >= 0");
  if (reconnect.initial_ms < 0 || reconnect.max_ms < reconnect.initial_ms)
    return InvalidArgument("turntable.reconnect: need 0 <= initial_ms <= max_ms");
  if (reconnect.attempts < 1) return InvalidArgument("turntable.reconnect.attempts must be >= 1");
  if (protocol == TurntableProtocol::kModbus)
    if (Status v = registers.Validate(); !v) return InvalidArgument("turntable.registers: " + v.error().message);
  return OkStatus();
}

namespace {
void ReadModbus(const config::Section& s, TurntableOptions& o) {
  o.transport = s.Choice("transport", {"tcp", "rtu"}, "tcp") == "rtu" ? ModbusTransport::kRtu : ModbusTransport::kTcp;
  const config::Section tcp = s.Child("tcp");
  tcp.RejectUnknownKeys({"host", "port", "unit_id"});
  o.tcp.host = tcp.String("host", o.tcp.host);
  if (o.tcp.host.empty()) tcp.Fail("host", "must not be empty: the controller's IP address or host name");
  o.tcp.port = static_cast<int>(tcp.Integer("port", o.tcp.port, 1, 65535));
  o.tcp.unit_id = static_cast<int>(tcp.Integer("unit_id", o.tcp.unit_id, 0, 255));
  const config::Section rtu = s.Child("rtu");
  rtu.RejectUnknownKeys({"device", "baud", "parity", "data_bits", "stop_bits", "slave_id", "rs485"});
  if (o.transport == ModbusTransport::kRtu) {
    o.rtu.device = rtu.String("device");
    if (o.rtu.device.empty()) rtu.Fail("device", "must not be empty for transport rtu: a tty path, e.g. /dev/ttyUSB0");
  } else
    o.rtu.device = rtu.String("device", "");
  o.rtu.baud = static_cast<int>(rtu.Integer("baud", o.rtu.baud, 50, 4000000));
  o.rtu.parity = rtu.Choice("parity", {"N", "E", "O"}, "N")[0];
  o.rtu.data_bits = static_cast<int>(rtu.Integer("data_bits", o.rtu.data_bits, 5, 8));
  o.rtu.stop_bits = static_cast<int>(rtu.Integer("stop_bits", o.rtu.stop_bits, 1, 2));
  o.rtu.slave_id = static_cast<int>(rtu.Integer("slave_id", o.rtu.slave_id, 1, 247));
  o.rtu.rs485 = rtu.Boolean("rs485", false);
  o.response_timeout_s = s.Number("response_timeout_s", o.response_timeout_s, 0.001, 3600);
  o.byte_timeout_s = s.Number("byte_timeout_s", o.byte_timeout_s, 0.001, 3600);
}

void ReadMotion(const config::Section& s, TurntableOptions& o) {
  o.deadband_deg = s.Number("deadband_deg", o.deadband_deg, 1e-9, 179);
  o.retries = static_cast<int>(s.Integer("retries", o.retries, 0, 100));
  o.move_timeout_s = s.Number("move_timeout_s", o.move_timeout_s, 0.001, 86400);
  o.command_timeout_s = s.Number("command_timeout_s", o.command_timeout_s, 0.001, 3600);
  o.poll_interval_ms = static_cast<int>(s.Integer("poll_interval_ms", o.poll_interval_ms, 1, 60000));
  o.move_start_grace_ms = static_cast<int>(s.Integer("move_start_grace_ms", o.move_start_grace_ms, 0, 60000));
  o.max_poll_errors = static_cast<int>(s.Integer("max_poll_errors", o.max_poll_errors, 0, 1000));
  const config::Section rc = s.Child("reconnect");
  rc.RejectUnknownKeys({"initial_ms", "max_ms", "attempts"});
  o.reconnect.initial_ms = static_cast<int>(rc.Integer("initial_ms", o.reconnect.initial_ms, 0, 600000));
  o.reconnect.max_ms = static_cast<int>(rc.Integer("max_ms", o.reconnect.max_ms, 0, 600000));
  if (o.reconnect.max_ms < o.reconnect.initial_ms)
    rc.Fail("max_ms", "must be >= initial_ms (" + std::to_string(o.reconnect.initial_ms) + ")");
  o.reconnect.attempts = static_cast<int>(rc.Integer("attempts", o.reconnect.attempts, 1, 1000));
}

void ReadCommand(const config::Section& parent, TurntableOptions& o) {
  const config::Section s = parent.Child("command");
  if (!s.IsDefined()) parent.Fail("command", "required for protocol command: {description, transport, tcp or serial}");
  s.RejectUnknownKeys({"description", "address", "transport", "tcp", "serial"});
  CommandOptions& c = o.command;
  c.set = CommandSet::FromConfig(s, "description");
  if (s.Has("address")) c.address = s.Integer("address", std::nullopt, 0, 99999999);
  if (c.set.UsesAddress() && c.Address() < 0)
    s.Fail("address", "required: the command set " + c.set.name + " sends {address} and has no default");
  c.transport = s.Choice("transport", {"tcp", "serial"}, "tcp") == "serial" ? CommandOptions::Transport::kSerial
                                                                            : CommandOptions::Transport::kTcp;
  const config::Section tcp = s.Child("tcp");
  tcp.RejectUnknownKeys({"host", "port"});
  const config::Section ser = s.Child("serial");
  if (c.transport == CommandOptions::Transport::kTcp) {
    if (ser.IsDefined()) s.Fail("serial", "only for transport serial");
    c.host = tcp.String("host", c.host);
    if (c.host.empty()) tcp.Fail("host", "must not be empty: the controller's IP address or host name");
    c.port = static_cast<int>(tcp.Integer("port", std::nullopt, 1, 65535));
  } else {
    if (tcp.IsDefined()) s.Fail("tcp", "only for transport tcp");
    SerialFromYaml(ser, c.serial, c.serial_transport, 9600);
  }
  // Angles the encoders and targets are written with must resolve the
  // deadband, or a move could never be judged complete.
  for (CommandOp op : {CommandOp::kMove, CommandOp::kReadEncoders, CommandOp::kReadState}) {
    if (!c.set.Has(op)) continue;
    for (const CommandExchange& x : c.set.op(op).exchanges)
      for (TemplateValue v : {TemplateValue::kAlpha, TemplateValue::kBeta}) {
        const ValueConverter* conv = op == CommandOp::kMove ? x.send.ConverterOf(v) : x.ReadConverterOf(v);
        if (conv && conv->Resolution() > o.deadband_deg)
          parent.Fail("deadband_deg",
                      Num(o.deadband_deg) + " deg is finer than the " + ToString(v) + " resolution " +
                          Num(conv->Resolution()) + " deg of converter " + conv->name + " (" + conv->Describe() +
                          ") in " + c.set.source + " " + x.Where() +
                          ": a move could never be judged complete; allowed: >= " + Num(conv->Resolution()));
      }
  }
}
}  // namespace

TurntableProtocol TurntableOptions::ProtocolFromYaml(const config::Section& s) {
  return s.Choice("protocol", {"modbus", "command"}, "modbus") == "command" ? TurntableProtocol::kCommand
                                                                            : TurntableProtocol::kModbus;
}

TurntableOptions TurntableOptions::FromYaml(const config::Section& s) {
  s.RejectUnknownKeys({"protocol", "transport", "tcp", "rtu", "response_timeout_s", "byte_timeout_s", "deadband_deg",
                       "retries", "move_timeout_s", "command_timeout_s", "poll_interval_ms", "move_start_grace_ms",
                       "max_poll_errors", "reconnect", "registers", "command"});
  TurntableOptions o;
  o.protocol = ProtocolFromYaml(s);
  if (o.protocol == TurntableProtocol::kModbus) {
    if (s.Has("command")) s.Fail("command", "only for protocol command (a command set described in YAML)");
    ReadModbus(s, o);
    ReadMotion(s, o);
    o.registers = RegisterMap::FromYaml(s.Child("registers"));
  } else {
    for (const char* k : kModbusOnly)
      if (s.Has(k))
        s.Fail(k,
               "only for protocol modbus; a command set's link is turntable.command.transport / tcp / serial "
               "and its timeouts are in its description");
    ReadMotion(s, o);
    ReadCommand(s, o);
  }
  if (Status v = o.Validate(); !v) s.Fail("", v.error().message);
  return o;
}

}  // namespace standcal::drivers
