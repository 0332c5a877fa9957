#include "queue_client.hpp"

#include <cstdio>
#include <filesystem>

#include "standcal/control/control_socket.hpp"
#include "standcal/run/exit_codes.hpp"
#include "standcal/settings/daemon_config.hpp"

namespace standcal::cli {

namespace {

namespace fs = std::filesystem;

// The daemon's socket: --socket, else DIR/control.sock, else the service's.
std::string SocketOf(const QueueArgs& a) {
  if (!a.socket.empty()) return a.socket;
  if (!a.data_dir.empty()) return (fs::path(a.data_dir) / "control.sock").string();
  return settings::ControlSocketOptions{}.socket_path;
}

}  // namespace

std::optional<control::FlatJsonObject> Ask(const std::string& cmd, const QueueArgs& a, const std::string& request,
                                           int& code, std::string* raw) {
  const std::string path = SocketOf(a);
  auto reply = control::SendControlRequest(path, request);
  if (!reply.ok()) {
    std::fprintf(stderr, "standcal %s: no daemon answers on %s: %s\n", cmd.c_str(), path.c_str(),
                 reply.error().message.c_str());
    code = run::kExitFailed;
    return std::nullopt;
  }
  if (raw) *raw = reply.value();
  auto parsed = control::ParseFlatJsonObject(reply.value(), 1 << 20);
  if (!parsed.ok()) {
    std::fprintf(stderr, "standcal %s: unreadable reply: %s\n", cmd.c_str(), parsed.error().message.c_str());
    code = run::kExitFailed;
    return std::nullopt;
  }
  const control::JsonValue* ok = parsed->Find("ok");
  if (!ok || ok->type != control::JsonValue::Type::kBool || !ok->boolean) {
    const control::JsonValue* error = parsed->Find("error");
    std::fprintf(stderr, "standcal %s: %s\n", cmd.c_str(),
                 error && error->type == control::JsonValue::Type::kString ? error->string.c_str() : "refused");
    code = run::kExitFailed;
    return std::nullopt;
  }
  code = run::kExitOk;
  return std::move(parsed).value();
}

double NumberIn(const control::FlatJsonObject& o, const char* key) {
  const control::JsonValue* v = o.Find(key);
  return v && v->type == control::JsonValue::Type::kNumber ? v->number : 0;
}

}  // namespace standcal::cli
