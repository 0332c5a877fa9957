#include "queue_client.hpp"

#include <cstdio>
#include <cstdlib>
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

QueueArgs ParseQueueArgs(const std::vector<std::string>& args) {
  QueueArgs a;
  for (size_t i = 0; i < args.size() && a.error.empty(); ++i) {
    auto value = [&](std::string& into) {
      if (i + 1 >= args.size())
        a.error = args[i] + " needs a value";
      else
        into = args[++i];
    };
    std::string repeat;
    if (args[i] == "--socket")
      value(a.socket);
    else if (args[i] == "--data-dir")
      value(a.data_dir);
    else if (args[i] == "--config")
      value(a.config);
    else if (args[i] == "--reason")
      value(a.reason);
    else if (args[i] == "--json")
      a.json = true;
    else if (args[i] == "--repeat") {
      value(repeat);
      char* end = nullptr;
      const long n = repeat.empty() ? 0 : std::strtol(repeat.c_str(), &end, 10);
      if (a.error.empty() && (end == nullptr || *end != '\0' || n < 1 || n > control::kMaxSubmitRepeat))
        a.error = "--repeat must be an integer from 1 to " + std::to_string(control::kMaxSubmitRepeat) + ", not '" +
                  repeat + "'";
      a.repeat = static_cast<int>(n);
    } else if (!args[i].empty() && args[i][0] != '-')
      a.positional.push_back(args[i]);
    else
      a.error = "unknown argument '" + args[i] + "'";
  }
  return a;
}

int Usage(const std::string& cmd, const std::string& why, const std::string& usage) {
  std::fprintf(stderr, "standcal %s: %s\nusage: standcal %s\n", cmd.c_str(), why.c_str(), usage.c_str());
  return run::kExitUsage;
}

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
