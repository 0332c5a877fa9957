#include "standcal/sim/endpoints.hpp"

#include <cstdlib>
#include <sstream>

namespace standcal::sim {

std::string Endpoints::ModbusText() const {
  return transport == Transport::kTcp ? "modbus-tcp " + host + ":" + std::to_string(tcp_port) : "modbus-rtu " + rtu_path;
}

std::vector<std::string> Endpoints::Lines() const { return {ModbusText(), "block-serial " + block_path}; }

bool Endpoints::Parse(const std::string& line) {
  std::istringstream in(line);
  std::string kind, where;
  in >> kind >> where;
  if (where.empty()) return false;
  if (kind == "modbus-tcp") {
    const auto colon = where.rfind(':');
    if (colon == std::string::npos) return false;
    const int port = std::atoi(where.substr(colon + 1).c_str());
    if (port <= 0 || port > 65535) return false;
    transport = Transport::kTcp;
    host = where.substr(0, colon);
    tcp_port = port;
    have_modbus_ = true;
    return true;
  }
  if (kind == "modbus-rtu") {
    transport = Transport::kRtu;
    rtu_path = where;
    have_modbus_ = true;
    return true;
  }
  if (kind == "block-serial") {
    block_path = where;
    return true;
  }
  return false;
}

bool Endpoints::Complete() const { return have_modbus_ && !block_path.empty(); }

}  // namespace standcal::sim
