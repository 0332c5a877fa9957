#pragma once
// `control:` — the control socket (standcal/control/control_socket.hpp).
#include <string>

#include "standcal/common/result.hpp"

namespace standcal::config {
class Section;
}

namespace standcal::settings {

// `control:` configuration.
struct ControlSocketOptions {
  std::string socket_path = "/run/standcal/control.sock";
  // Group whose members may use the socket (chown of the socket file and the
  // peer check). Empty: only root and the daemon's own user.
  std::string group = "standcal";
  int max_request_bytes = 4096;        // a longer line gets an error reply and is closed
  int max_clients = 16;                // more concurrent connections are refused
  int client_idle_timeout_ms = 10000;  // connections idle this long are closed
  [[nodiscard]] Status Validate() const;
  static ControlSocketOptions FromYaml(const config::Section& control);  // throws ConfigError
};

}  // namespace standcal::settings
