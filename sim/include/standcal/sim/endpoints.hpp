#pragma once
// Where a running standsim serves: the lines it prints before serving
// (docs/simulator.md) and the one parser of them, used by every launcher.
#include <string>
#include <vector>

#include "standcal/sim/options.hpp"

namespace standcal::sim {

struct Endpoints {
  Transport transport = Transport::kTcp;
  std::string host = "127.0.0.1";
  int tcp_port = 0;        // TCP: the bound port
  std::string rtu_path;    // RTU: the pty slave the client opens
  std::string block_path;  // the block stream's pty slave
  // With `command:` (a command-set stand, docs/simulator.md): where the
  // command set is served, TCP (command_tcp_port > 0 on command_host) or a
  // pty slave (command_path).
  std::string command_host = "127.0.0.1";
  int command_tcp_port = 0;
  std::string command_path;
  // "modbus-tcp 127.0.0.1:PORT" or "modbus-rtu /dev/pts/N", then, when a
  // command set is served, "command-tcp 127.0.0.1:PORT" or
  // "command-serial /dev/pts/K", then "block-serial /dev/pts/M".
  std::vector<std::string> Lines() const;
  // Takes one printed line; false if it is not an endpoint line.
  bool Parse(const std::string& line);
  // Both the Modbus and the block endpoint are known.
  bool Complete() const;
  std::string ModbusText() const;  // "modbus-tcp 127.0.0.1:1502" / "modbus-rtu /dev/pts/4"
  bool HasCommand() const { return command_tcp_port > 0 || !command_path.empty(); }
  // "command-tcp 127.0.0.1:1503" / "command-serial /dev/pts/5"; "" without a command set.
  std::string CommandText() const;

 private:
  bool have_modbus_ = false;
};

}  // namespace standcal::sim
