#include "standcal/sim/endpoints.hpp"

#include <cstdlib>
#include <sstream>

namespace standcal::sim {

std::string Endpoints::ModbusText() const {
  return transport == Transport::kTcp ? "modbus-tcp " + host + ":" + std::to_string(tcp_port)
                                      : "modbus-rtu " + rtu_path;
}

std::string Endpoints::CommandText() const {
  if (command_tcp_port > 0) return "command-tcp " + command_host + ":" + std::to_string(command_tcp_port);
  if (!command_path.empty()) return "command-serial " + command_path;
  return "";
}

std::vector<std::string> Endpoints::Lines() const {
  std::vector<std::string> l{ModbusText()};
  if (HasCommand()) l.push_back(CommandText());
  for (size_t i = 1; i < block_paths.size(); ++i)
    l.push_back("block-serial-" + std::to_string(i) + " " + block_paths[i]);
  l.push_back("block-serial " + block_path);
  return l;
}

std::vector<std::string> Endpoints::BlockPaths() const {
  std::vector<std::string> all = block_paths;
  if (all.empty()) all.emplace_back();
  all[0] = block_path;
  return all;
}

namespace {
// "host:port" -> host, port; false unless the port is 1..65535.
bool SplitHostPort(const std::string& where, std::string* host, int* port) {
  const auto colon = where.rfind(':');
  if (colon == std::string::npos) return false;
  const int p = std::atoi(where.substr(colon + 1).c_str());
  if (p <= 0 || p > 65535) return false;
  *host = where.substr(0, colon);
  *port = p;
  return true;
}
}  // namespace

bool Endpoints::Parse(const std::string& line) {
  std::istringstream in(line);
  std::string kind, where;
  in >> kind >> where;
  if (where.empty()) return false;
  if (kind == "modbus-tcp") {
    if (!SplitHostPort(where, &host, &tcp_port)) return false;
    transport = Transport::kTcp;
    have_modbus_ = true;
    return true;
  }
  if (kind == "command-tcp") return SplitHostPort(where, &command_host, &command_tcp_port);
  if (kind == "command-serial") {
    command_path = where;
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
    if (block_paths.empty()) block_paths.emplace_back();
    block_paths[0] = where;
    return true;
  }
  const std::string numbered = "block-serial-";
  if (kind.rfind(numbered, 0) == 0) {
    const std::string digits = kind.substr(numbered.size());
    if (digits.empty() || digits.size() > 2 || digits.find_first_not_of("0123456789") != std::string::npos)
      return false;
    const size_t index = std::stoul(digits);
    if (index < 1 || index >= SimOptions::kMaxBlocks) return false;
    if (block_paths.size() <= index) block_paths.resize(index + 1);
    block_paths[index] = where;
    return true;
  }
  return false;
}

bool Endpoints::Complete() const {
  if (!have_modbus_ || block_path.empty()) return false;
  for (size_t i = 1; i < block_paths.size(); ++i)
    if (block_paths[i].empty()) return false;
  return true;
}

}  // namespace standcal::sim
