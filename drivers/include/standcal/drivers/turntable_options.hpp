#pragma once
// The `turntable:` section of the config (docs/protocols.md §3): which
// protocol the controller speaks (Modbus with a register map, or a command
// set described in YAML), its link, and the motion options every protocol
// shares (MotionSupervisor).
#include <optional>
#include <string>

#include "standcal/common/result.hpp"
#include "standcal/drivers/command_set.hpp"
#include "standcal/drivers/motion_supervisor.hpp"
#include "standcal/drivers/reconnect_backoff.hpp"
#include "standcal/drivers/register_map.hpp"
#include "standcal/drivers/serial_transport.hpp"

namespace standcal::config {
class Section;
}

namespace standcal::drivers {

enum class TurntableProtocol { kModbus, kCommand };
const char* ToString(TurntableProtocol p);  // "modbus", "command"

enum class ModbusTransport { kTcp, kRtu };

struct ModbusTcpOptions {
  std::string host = "127.0.0.1";
  int port = 502;
  int unit_id = 1;
};

struct ModbusRtuOptions {
  std::string device;  // required for rtu
  int baud = 115200;
  char parity = 'N';  // N, E, O
  int data_bits = 8;
  int stop_bits = 1;
  int slave_id = 1;
  bool rs485 = false;  // modbus_rtu_set_serial_mode(RS485); fails on a pty
};

// `turntable.command` (protocol command): the description and the link.
struct CommandOptions {
  enum class Transport { kTcp, kSerial };
  CommandSet set;               // `description:` (file or inline)
  std::optional<long> address;  // the value of {address}; default: the description's
  Transport transport = Transport::kTcp;
  std::string host = "127.0.0.1";  // tcp
  int port = 0;                    // tcp, required
  SerialSettings serial;           // serial (device required)
  TransportKind serial_transport = TransportKind::kAuto;

  // The address in effect (-1: none).
  long Address() const { return address ? *address : set.address ? *set.address : -1; }
  [[nodiscard]] Status Validate() const;
  std::string Describe() const;  // "command set NAME over tcp 127.0.0.1:4001, address 8"
};

struct TurntableOptions {
  TurntableProtocol protocol = TurntableProtocol::kModbus;
  ModbusTransport transport = ModbusTransport::kTcp;
  ModbusTcpOptions tcp;
  ModbusRtuOptions rtu;
  double response_timeout_s = 2.0;  // whole reply (libmodbus default 0.5 s is too short for slow controllers)
  double byte_timeout_s = 0.5;      // between bytes of a reply
  double deadband_deg = 0.001;      // RDBD: both encoders within this of the target (modulo 360)
  int retries = 2;                  // RTRY: re-commands of a move that ended outside the deadband
  double move_timeout_s = 120;      // per move attempt
  double command_timeout_s = 5;     // enable / fault reset must show in the status within this
  int poll_interval_ms = 50;        // status+encoder polling during a move
  int move_start_grace_ms = 250;    // a move not seen moving within this is judged on the encoders
  int max_poll_errors = 3;          // consecutive failed polls during a move before it fails
  ReconnectOptions reconnect;
  RegisterMap registers;   // protocol modbus
  CommandOptions command;  // protocol command

  MotionOptions Motion() const;
  [[nodiscard]] Status Validate() const;
  // `section` is the `turntable:` mapping (e.g. root.Child("turntable")).
  // Throws config::ConfigError (file, key, allowed values) at start-up only.
  static TurntableOptions FromYaml(const config::Section& section);
  // Only `turntable.protocol` (default modbus), for what must be known
  // before the rest of the section is read (the simulated backends' placeholders).
  static TurntableProtocol ProtocolFromYaml(const config::Section& section);
};

}  // namespace standcal::drivers
