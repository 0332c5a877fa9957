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
  std::string block_path;  // the (first) block stream's pty slave
  // With several blocks (`blocks:`): every block's pty slave, in the order of
  // SimOptions::Block(i); [0] is block_path. Empty or one entry: one block.
  std::vector<std::string> block_paths;
  // With `command:` (a command-set stand, docs/simulator.md): where the
  // command set is served, TCP (command_tcp_port > 0 on command_host) or a
  // pty slave (command_path).
  std::string command_host = "127.0.0.1";
  int command_tcp_port = 0;
  std::string command_path;
  // "modbus-tcp 127.0.0.1:PORT" or "modbus-rtu /dev/pts/N", then, when a
  // command set is served, "command-tcp 127.0.0.1:PORT" or
  // "command-serial /dev/pts/K", then, with several blocks,
  // "block-serial-I /dev/pts/J" for each block I >= 1 (its index in
  // `blocks:`), and last "block-serial /dev/pts/M" (the first block's). A
  // reader of one block stops at block-serial, as before several blocks.
  std::vector<std::string> Lines() const;
  // Takes one printed line; false if it is not an endpoint line.
  bool Parse(const std::string& line);
  // The Modbus endpoint and every block's are known.
  bool Complete() const;
  // Every block's path (block_path first), whichever way they were set.
  std::vector<std::string> BlockPaths() const;
  std::string ModbusText() const;  // "modbus-tcp 127.0.0.1:1502" / "modbus-rtu /dev/pts/4"
  bool HasCommand() const { return command_tcp_port > 0 || !command_path.empty(); }
  // "command-tcp 127.0.0.1:1503" / "command-serial /dev/pts/5"; "" without a command set.
  std::string CommandText() const;

 private:
  bool have_modbus_ = false;
};

}  // namespace standcal::sim
