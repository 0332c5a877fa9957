// `standcal submit | queue | cancel`: the daemon's run queue over its control
// socket (docs/daemon.md §7).
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "standcal/control/control_socket.hpp"
#include "standcal/daemon/cli.hpp"
#include "standcal/daemon/queue_requests.hpp"

namespace standcal::daemon {

namespace {

namespace fs = std::filesystem;

struct QueueArgs {
  std::string socket, data_dir, config, reason;
  int repeat = 1;
  bool json = false;
  std::vector<std::string> positional;
  std::string error;
};

constexpr const char* kSocketUsage = "[--socket PATH | --data-dir DIR]";

QueueArgs Parse(const std::vector<std::string>& args) {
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

// The daemon's socket: --socket, else DIR/control.sock, else the service's.
std::string SocketOf(const QueueArgs& a) {
  if (!a.socket.empty()) return a.socket;
  if (!a.data_dir.empty()) return (fs::path(a.data_dir) / "control.sock").string();
  return settings::ControlSocketOptions{}.socket_path;
}

int Usage(const std::string& cmd, const std::string& why, const std::string& usage) {
  std::fprintf(stderr, "standcal %s: %s\nusage: standcal %s\n", cmd.c_str(), why.c_str(), usage.c_str());
  return run::kExitUsage;
}

// Sends one request; the parsed reply, or an exit code after printing why.
std::optional<control::FlatJsonObject> Ask(const std::string& cmd, const QueueArgs& a, const std::string& request,
                                           int& code, std::string* raw = nullptr) {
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

int Submit(const std::vector<std::string>& args) {
  const std::string usage = "submit --config FILE [--repeat N] " + std::string(kSocketUsage);
  QueueArgs a = Parse(args);
  if (a.error.empty() && a.config.empty()) a.error = "--config FILE is required";
  if (a.error.empty() && !a.positional.empty()) a.error = "unexpected argument '" + a.positional[0] + "'";
  if (!a.error.empty()) return Usage("submit", a.error, usage);
  std::error_code ec;
  // The daemon reads the file when the item's turn comes, from its own
  // working directory: the path it gets is absolute.
  const std::string config = fs::absolute(a.config, ec).lexically_normal().string();
  if (ec || !fs::is_regular_file(config, ec)) return Usage("submit", "--config " + a.config + ": no such file", usage);
  int code = run::kExitOk;
  auto reply =
      Ask("submit", a,
          control::FlatJsonWriter().Add("cmd", "submit").Add("config", config).Add("repeat", a.repeat).str(), code);
  if (!reply) return code;
  const int first = static_cast<int>(NumberIn(*reply, "first_id"));
  const int last = static_cast<int>(NumberIn(*reply, "last_id"));
  if (first == last)
    std::printf("submitted: item %d (%s)\n", first, config.c_str());
  else
    std::printf("submitted: items %d to %d (%s, %d runs)\n", first, last, config.c_str(), a.repeat);
  return run::kExitOk;
}

void PrintListing(const QueueListing& l) {
  int running = 0;
  for (const store::QueueItem& q : l.items) running += q.state == store::QueueItemState::kRunning;
  std::printf("queue: %d running, %d pending%s%s\n", running, l.pending, l.flags.paused ? "; paused: " : "",
              l.flags.paused ? l.flags.pause_reason.c_str() : "");
  if (l.finished_omitted > 0) std::printf("(%d older finished items not shown)\n", l.finished_omitted);
  if (l.items.empty()) return;
  std::printf("%5s  %-9s  %-7s  %-22s  %-24s  %s\n", "ID", "STATE", "REPEAT", "RUN", "ENDED", "CONFIG");
  for (const store::QueueItem& q : l.items) {
    const std::string repeat = std::to_string(q.repeat_index) + "/" + std::to_string(q.repeat_total);
    std::printf("%5lld  %-9s  %-7s  %-22s  %-24s  %s\n", static_cast<long long>(q.id), ToString(q.state),
                repeat.c_str(), q.run_id.empty() ? "-" : q.run_id.c_str(),
                q.ended_utc.empty() ? "-" : q.ended_utc.c_str(), q.config_path.c_str());
    if (!q.reason.empty()) std::printf("%5s  reason: %s\n", "", q.reason.c_str());
  }
  if (l.pending_omitted > 0) std::printf("(%d more pending items not shown)\n", l.pending_omitted);
}

int Queue(const std::vector<std::string>& args) {
  const std::string usage =
      "queue [--json] | queue pause [--reason TEXT] | queue resume   " + std::string(kSocketUsage);
  QueueArgs a = Parse(args);
  if (a.error.empty() && !a.config.empty()) a.error = "--config is an option of submit";
  if (a.error.empty() && a.positional.size() > 1) a.error = "unexpected argument '" + a.positional[1] + "'";
  const std::string verb = a.positional.empty() ? "" : a.positional[0];
  if (a.error.empty() && !verb.empty() && verb != "pause" && verb != "resume")
    a.error = "unknown queue command '" + verb + "'; expected pause or resume";
  if (a.error.empty() && !a.reason.empty() && verb != "pause") a.error = "--reason goes with `queue pause`";
  if (!a.error.empty()) return Usage("queue", a.error, usage);
  int code = run::kExitOk;
  if (!verb.empty()) {
    control::FlatJsonWriter w;
    w.Add("cmd", verb == "pause" ? "queue_pause" : "queue_resume");
    if (!a.reason.empty()) w.Add("reason", a.reason);
    auto reply = Ask("queue " + verb, a, w.str(), code);
    if (!reply) return code;
    std::printf("queue %s: %s\n", verb.c_str(),
                verb == "pause" ? "paused (the running item finishes; no new one starts)" : "resumed");
    return run::kExitOk;
  }
  std::string raw;
  auto reply = Ask("queue", a, control::FlatJsonWriter().Add("cmd", "queue").str(), code, &raw);
  if (!reply) return code;
  if (a.json) {
    std::printf("%s\n", raw.c_str());
    return run::kExitOk;
  }
  auto listing = ParseQueueReply(*reply);
  if (!listing.ok()) {
    std::fprintf(stderr, "standcal queue: %s\n", listing.error().message.c_str());
    return run::kExitFailed;
  }
  PrintListing(listing.value());
  return run::kExitOk;
}

int Cancel(const std::vector<std::string>& args) {
  const std::string usage = "cancel ID " + std::string(kSocketUsage);
  QueueArgs a = Parse(args);
  char* end = nullptr;
  const long long id = a.positional.size() == 1 ? std::strtoll(a.positional[0].c_str(), &end, 10) : 0;
  if (a.error.empty() && (a.positional.size() != 1 || end == nullptr || *end != '\0' || id < 1))
    a.error = a.positional.empty() ? "the item's ID is required (`standcal queue` lists them)"
                                   : "ID must be one integer >= 1 (`standcal queue` lists them)";
  if (!a.error.empty()) return Usage("cancel", a.error, usage);
  int code = run::kExitOk;
  auto reply =
      Ask("cancel", a, control::FlatJsonWriter().Add("cmd", "cancel").Add("id", static_cast<int64_t>(id)).str(), code);
  if (!reply) return code;
  const control::JsonValue* now = reply->Find("now");
  const bool aborting = now && now->type == control::JsonValue::Type::kString && now->string == "aborting";
  std::printf("cancel: item %lld %s\n", id, aborting ? "is running: its run is being aborted" : "cancelled");
  return run::kExitOk;
}

}  // namespace

int QueueCommand(const std::string& command, const std::vector<std::string>& args) {
  if (command == "submit") return Submit(args);
  if (command == "cancel") return Cancel(args);
  return Queue(args);
}

}  // namespace standcal::daemon
