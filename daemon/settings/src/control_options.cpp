#include "standcal/settings/control_options.hpp"

#include <sys/un.h>

#include <string>

#include "standcal/config/section.hpp"

namespace standcal::settings {

Status ControlSocketOptions::Validate() const {
  if (socket_path.empty() || socket_path[0] != '/')
    return InvalidArgument("control.socket_path must be an absolute path");
  if (socket_path.size() >= sizeof(sockaddr_un{}.sun_path))
    return InvalidArgument("control.socket_path is longer than " + std::to_string(sizeof(sockaddr_un{}.sun_path) - 1) +
                           " bytes");
  if (max_request_bytes < 64 || max_request_bytes > 65536)
    return InvalidArgument("control.max_request_bytes must be in [64, 65536]");
  if (max_clients < 1) return InvalidArgument("control.max_clients must be >= 1");
  if (client_idle_timeout_ms < 100) return InvalidArgument("control.client_idle_timeout_ms must be >= 100");
  return OkStatus();
}

ControlSocketOptions ControlSocketOptions::FromYaml(const config::Section& s) {
  s.RejectUnknownKeys({"socket_path", "group", "max_request_bytes", "max_clients", "client_idle_timeout_ms"});
  ControlSocketOptions o;
  o.socket_path = s.String("socket_path", o.socket_path);
  o.group = s.String("group", o.group);
  o.max_request_bytes = static_cast<int>(s.Integer("max_request_bytes", o.max_request_bytes, 64, 65536));
  o.max_clients = static_cast<int>(s.Integer("max_clients", o.max_clients, 1, 1024));
  o.client_idle_timeout_ms =
      static_cast<int>(s.Integer("client_idle_timeout_ms", o.client_idle_timeout_ms, 100, 3600000));
  if (Status v = o.Validate(); !v) s.Fail("", v.error().message);
  return o;
}

}  // namespace standcal::settings
