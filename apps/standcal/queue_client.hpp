#pragma once
// What `standcal submit`, `queue` and `cancel` share: one request to the
// daemon's control socket (docs/daemon.md §7).
#include <optional>
#include <string>
#include <vector>

#include "command_args.hpp"
#include "standcal/control/control_protocol.hpp"

namespace standcal::cli {

// Sends one request to the daemon's socket (--socket, else DIR/control.sock,
// else the service's); the parsed reply, or an exit code after printing why.
std::optional<control::FlatJsonObject> Ask(const std::string& cmd, const QueueArgs& a, const std::string& request,
                                           int& code, std::string* raw = nullptr);

// A number of the reply; 0 when missing.
double NumberIn(const control::FlatJsonObject& o, const char* key);

}  // namespace standcal::cli
