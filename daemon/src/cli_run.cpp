// `standcal run | daemon | status | pause | resume | abort | report`.
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "standcal/control/control_protocol.hpp"
#include "standcal/daemon/cli.hpp"
#include "standcal/daemon/hardware.hpp"
#include "standcal/daemon/queue_daemon.hpp"
#include "standcal/planning/accuracy_record.hpp"
#include "standcal/run/run.hpp"
#include "standcal/run/stored_run.hpp"

namespace standcal::daemon {

namespace {

namespace fs = std::filesystem;
std::atomic<bool> g_stop_requested{false};

void OnSignal(int) { g_stop_requested.store(true); }

struct Args {
  std::string config, data_dir, socket, reason, run;
  bool json = false;
  bool once = false;  // daemon --once
  std::string error;
};

Args ParseArgs(const std::vector<std::string>& args, bool allow_positional) {
  Args a;
  for (size_t i = 0; i < args.size(); ++i) {
    auto value = [&](std::string& into) {
      if (i + 1 >= args.size())
        a.error = args[i] + " needs a value";
      else
        into = args[++i];
    };
    if (args[i] == "--config")
      value(a.config);
    else if (args[i] == "--data-dir")
      value(a.data_dir);
    else if (args[i] == "--socket")
      value(a.socket);
    else if (args[i] == "--reason")
      value(a.reason);
    else if (args[i] == "--json")
      a.json = true;
    else if (args[i] == "--once")
      a.once = true;
    else if (allow_positional && a.run.empty() && args[i][0] != '-')
      a.run = args[i];
    else
      a.error = "unknown argument '" + args[i] + "'";
  }
  return a;
}

int RunOrDaemon(const std::vector<std::string>& args, bool daemon_mode) {
  const char* name = daemon_mode ? "daemon" : "run";
  Args a = ParseArgs(args, false);
  if (a.once && !daemon_mode) a.error = "--once is an option of `standcal daemon`";
  if (!a.error.empty() || a.config.empty() || (!daemon_mode && a.data_dir.empty())) {
    std::fprintf(stderr, "standcal %s: %s\nusage: standcal %s --config FILE %s [--socket PATH]\n", name,
                 a.error.empty() ? "missing arguments" : a.error.c_str(), name,
                 daemon_mode ? "[--data-dir DIR] [--once]" : "--data-dir DIR");
    return run::kExitUsage;
  }
  settings::DaemonConfig config;
  try {
    config = settings::LoadDaemonConfig(a.config);
    // --socket: the control socket of this instance (standcal@.service gives
    // each bench its own), over control.socket_path.
    if (!a.socket.empty()) {
      config.control.socket_path = a.socket;
      config.control_configured = true;
      if (std::string why = config.control.Validate(); !why.empty())
        throw config::ConfigError("(command line)", "--socket", why);
    }
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "standcal %s: configuration error: %s\n", name, e.what());
    return run::kExitUsage;
  }
  spdlog::set_default_logger(spdlog::stderr_color_mt("standcal"));
  spdlog::set_pattern(daemon_mode ? "%l: %v" : "%H:%M:%S %l: %v");  // the journal adds its own time stamps
  if (!daemon_mode) spdlog::set_level(spdlog::level::warn);
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);

  run::RunContext ctx;
  ctx.data_dir = a.data_dir.empty() ? config.store.data_dir : a.data_dir;
  ctx.foreground = !daemon_mode;
  ctx.stop_requested = &g_stop_requested;
  ctx.make_hardware = MakeHardware;
  control::Notifier notifier = control::Notifier::FromEnvironment();
  ctx.notifier = &notifier;
  std::error_code ec;
  fs::create_directories(ctx.data_dir, ec);
  if (ec) {
    std::fprintf(stderr, "standcal %s: cannot create the data directory %s: %s\n", name, ctx.data_dir.c_str(),
                 ec.message().c_str());
    return run::kExitFailed;
  }
  if (daemon_mode) {
    // The daemon stays up between runs, working through its queue
    // (queue_daemon.hpp); --once: until nothing is pending.
    QueueDaemonContext q;
    q.data_dir = ctx.data_dir;
    q.once = a.once;
    q.stop_requested = &g_stop_requested;
    q.notifier = &notifier;
    return RunQueueDaemon(config, q);
  }
  const run::RunSummary summary = run::ExecuteRun(config, ctx);
  (void)notifier.NotifyStopping(summary.BriefReport());  // no systemd listening is not an error
  std::printf("\n%s\n", summary.BriefReport().c_str());
  return summary.completed ? run::kExitOk : run::kExitFailed;
}

std::string SocketPath(const Args& a) {
  if (!a.socket.empty()) return a.socket;
  if (!a.data_dir.empty()) return (fs::path(a.data_dir) / "control.sock").string();
  if (!a.config.empty()) {
    try {
      // A foreground run of a config without control.socket_path listens
      // beside its data (run_loop.cpp); the service on control.socket_path.
      const settings::DaemonConfig config = settings::LoadDaemonConfig(a.config);
      const std::string beside_data = (fs::path(config.store.data_dir) / "control.sock").string();
      std::error_code ec;
      if (!config.control_configured && fs::exists(beside_data, ec)) return beside_data;
      return config.control.socket_path;
    } catch (const config::ConfigError&) {
    }
  }
  return settings::ControlSocketOptions{}.socket_path;
}

std::string Number(const control::FlatJsonObject& o, const char* key, const char* format) {
  const control::JsonValue* v = o.Find(key);
  if (!v || v->type != control::JsonValue::Type::kNumber) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v->number);
  return buf;
}
std::string Text(const control::FlatJsonObject& o, const char* key) {
  const control::JsonValue* v = o.Find(key);
  return v && v->type == control::JsonValue::Type::kString ? v->string : "";
}

int Control(const std::string& cmd, const std::vector<std::string>& args) {
  Args a = ParseArgs(args, false);
  if (!a.error.empty()) {
    std::fprintf(stderr, "standcal %s: %s\nusage: standcal %s [--socket PATH | --data-dir DIR | --config FILE]%s\n",
                 cmd.c_str(), a.error.c_str(), cmd.c_str(), cmd == "status" ? " [--json]" : " [--reason TEXT]");
    return run::kExitUsage;
  }
  control::FlatJsonWriter request;
  request.Add("cmd", cmd);
  if (!a.reason.empty()) request.Add("reason", a.reason);
  const std::string path = SocketPath(a);
  auto reply = control::SendControlRequest(path, request.str());
  if (!reply.ok()) {
    // Without --data-dir the operator may have meant a foreground run, which
    // listens in its own data directory.
    const char* hint = a.data_dir.empty() && a.socket.empty()
                           ? "\n(a foreground `standcal run` listens in its data directory: use --data-dir DIR)"
                           : "";
    std::fprintf(stderr, "standcal %s: no daemon answers on %s: %s%s\n", cmd.c_str(), path.c_str(),
                 reply.error().message.c_str(), hint);
    return run::kExitFailed;
  }
  auto parsed = control::ParseFlatJsonObject(reply.value(), 1 << 20);
  if (a.json || !parsed.ok()) {
    std::printf("%s\n", reply.value().c_str());
    return parsed.ok() ? run::kExitOk : run::kExitFailed;
  }
  const control::FlatJsonObject& o = parsed.value();
  const control::JsonValue* ok = o.Find("ok");
  if (ok && ok->type == control::JsonValue::Type::kBool && !ok->boolean) {
    std::fprintf(stderr, "standcal %s: %s\n", cmd.c_str(), Text(o, "error").c_str());
    return run::kExitFailed;
  }
  if (cmd != "status") {
    std::printf("%s: sent (run %s, now %s)\n", cmd.c_str(), Text(o, "run_id").c_str(), Text(o, "phase").c_str());
    return run::kExitOk;
  }
  if (Text(o, "phase") == "idle") {
    std::printf("idle: no run in progress (`standcal queue` lists the daemon's queue)\n");
    return run::kExitOk;
  }
  const control::JsonValue* done = o.Find("positions_done");
  const control::JsonValue* total = o.Find("positions_total");
  const double d = done && done->type == control::JsonValue::Type::kNumber ? done->number : 0;
  const double t = total && total->type == control::JsonValue::Type::kNumber ? total->number : 0;
  std::printf("run %s: %s\n", Text(o, "run_id").c_str(), Text(o, "phase").c_str());
  std::printf("position %s of %s (attempt %s), alpha %s°, beta %s°\n", Number(o, "position", "%.0f").c_str(),
              Number(o, "positions_total", "%.0f").c_str(), Number(o, "attempt", "%.0f").c_str(),
              Number(o, "planned_alpha_deg", "%.3f").c_str(), Number(o, "planned_beta_deg", "%.3f").c_str());
  if (isatty(STDOUT_FILENO) && t > 0) {
    const int width = 40, filled = int(width * d / t);
    std::printf("[%s%s] %.0f/%.0f\n", std::string(size_t(filled), '#').c_str(),
                std::string(size_t(width - filled), '.').c_str(), d, t);
  } else {
    std::printf("done %.0f of %.0f\n", d, t);
  }
  std::printf("ETA %s s; checks: alpha spread %s°, accel spread %s / %s / %s\n", Number(o, "eta_s", "%.0f").c_str(),
              Number(o, "alpha_spread_deg", "%.2e").c_str(), Number(o, "a1_spread", "%.2e").c_str(),
              Number(o, "a2_spread", "%.2e").c_str(), Number(o, "a3_spread", "%.2e").c_str());
  if (Number(o, "consistency_ratio", "%.3f") != "-")
    std::printf("consistency: sigma_min / sigma = %s (<= 1: the data fit the model within sigma)\n",
                Number(o, "consistency_ratio", "%.3f").c_str());
  if (!Text(o, "last_error").empty()) std::printf("last error: %s\n", Text(o, "last_error").c_str());
  return run::kExitOk;
}

int Report(const std::vector<std::string>& args) {
  Args a = ParseArgs(args, true);
  if (!a.error.empty()) {
    std::fprintf(stderr, "standcal report: %s\nusage: standcal report [RUN-DIR | RUN-ID --data-dir DIR]\n",
                 a.error.c_str());
    return run::kExitUsage;
  }
  std::string dir = a.run;
  if (dir.empty() || !fs::exists(dir)) {
    if (a.data_dir.empty()) {
      std::fprintf(stderr, "standcal report: give a run directory, or a run id with --data-dir DIR\n");
      return run::kExitUsage;
    }
    if (dir.empty()) {
      // The newest run in the data directory.
      fs::file_time_type newest{};
      for (const auto& e : fs::directory_iterator(a.data_dir))
        if (e.is_directory() && fs::exists(e.path() / "run.sqlite") && e.last_write_time() >= newest) {
          newest = e.last_write_time();
          dir = e.path().string();
        }
    } else {
      dir = (fs::path(a.data_dir) / dir).string();
    }
  }
  auto store = store::RunStore::Open(dir, store::RunStore::Mode::kReadOnly);
  if (!store.ok()) {
    std::fprintf(stderr, "standcal report: %s\n", store.error().message.c_str());
    return run::kExitFailed;
  }
  auto meta = store->Metadata();
  if (!meta.ok()) {
    std::fprintf(stderr, "standcal report: %s\n", meta.error().message.c_str());
    return run::kExitFailed;
  }
  auto stored = run::EstimateStoredRun(store.value(), meta.value(), dir);
  if (!stored.ok()) {
    std::fprintf(stderr, "standcal report: %s\n", stored.error().message.c_str());
    return run::kExitFailed;
  }
  const run::ReportOutcome& r = stored->report;
  std::printf("%s\nreport: %s/report.yaml, report.html, report.svg, positions.csv\n", r.message.c_str(),
              r.report_dir.c_str());
  return r.ok ? run::kExitOk : run::kExitFailed;
}

}  // namespace

int RunCommand(const std::vector<std::string>& args) { return RunOrDaemon(args, false); }
int DaemonCommand(const std::vector<std::string>& args) { return RunOrDaemon(args, true); }
int ControlSocketCommand(const std::string& cmd, const std::vector<std::string>& args) { return Control(cmd, args); }
int ReportCommand(const std::vector<std::string>& args) { return Report(args); }

}  // namespace standcal::daemon
