#pragma once
// What `standcal submit`, `queue` and `cancel` share: their options and one
// request to the daemon's control socket (docs/daemon.md §7).
#include <optional>
#include <string>
#include <vector>

#include "standcal/control/control_protocol.hpp"

namespace standcal::cli {

struct QueueArgs {
  std::string socket, data_dir, config, reason;
  int repeat = 1;
  bool json = false;
  std::vector<std::string> positional;
  std::string error;
};

inline constexpr const char* kSocketUsage = "[--socket PATH | --data-dir DIR]";

QueueArgs ParseQueueArgs(const std::vector<std::string>& args);

// Prints "standcal CMD: WHY" and the usage line; returns the usage exit code.
int Usage(const std::string& cmd, const std::string& why, const std::string& usage);

// Sends one request to the daemon's socket (--socket, else DIR/control.sock,
// else the service's); the parsed reply, or an exit code after printing why.
std::optional<control::FlatJsonObject> Ask(const std::string& cmd, const QueueArgs& a, const std::string& request,
                                           int& code, std::string* raw = nullptr);

// A number of the reply; 0 when missing.
double NumberIn(const control::FlatJsonObject& o, const char* key);

}  // namespace standcal::cli
