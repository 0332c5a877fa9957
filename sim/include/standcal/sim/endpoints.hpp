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
  int tcp_port = 0;           // TCP: the bound port
  std::string rtu_path;       // RTU: the pty slave the client opens
  std::string block_path;     // the block stream's pty slave
  // "modbus-tcp 127.0.0.1:PORT" or "modbus-rtu /dev/pts/N", then "block-serial /dev/pts/M".
  std::vector<std::string> Lines() const;
  // Takes one printed line; false if it is not an endpoint line.
  bool Parse(const std::string& line);
  // Both the Modbus and the block endpoint are known.
  bool Complete() const;
  std::string ModbusText() const;  // "modbus-tcp 127.0.0.1:1502" / "modbus-rtu /dev/pts/4"

 private:
  bool have_modbus_ = false;
};

}  // namespace standcal::sim
