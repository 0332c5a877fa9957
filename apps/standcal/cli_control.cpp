// `standcal status [--json] | pause | resume | abort [--reason TEXT]`: talk to
// a running run over its control socket (--socket PATH, --data-dir DIR or
// --config FILE; docs/daemon.md §4).
#include <unistd.h>

#include <fmt/format.h>
#include <cstdio>
#include <filesystem>

#include "cli.hpp"
#include "standcal/control/control_protocol.hpp"
#include "standcal/control/control_socket.hpp"
#include "standcal/run/exit_codes.hpp"
#include "standcal/settings/daemon_config.hpp"

namespace standcal::cli {

namespace {

namespace fs = std::filesystem;

std::string SocketPath(const CommandArgs& a) {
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

std::string Number(const control::FlatJsonObject& o, const char* key, fmt::format_string<double> format) {
  const control::JsonValue* v = o.Find(key);
  if (!v || v->type != control::JsonValue::Type::kNumber) return "-";
  return fmt::format(format, double{v->number});
}
std::string Text(const control::FlatJsonObject& o, const char* key) {
  const control::JsonValue* v = o.Find(key);
  return v && v->type == control::JsonValue::Type::kString ? v->string : "";
}

}  // namespace

int ControlSocketCommand(const std::string& cmd, const CommandArgs& a) {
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
  std::printf("position %s of %s (attempt %s), alpha %s°, beta %s°\n", Number(o, "position", "{:.0f}").c_str(),
              Number(o, "positions_total", "{:.0f}").c_str(), Number(o, "attempt", "{:.0f}").c_str(),
              Number(o, "planned_alpha_deg", "{:.3f}").c_str(), Number(o, "planned_beta_deg", "{:.3f}").c_str());
  if (isatty(STDOUT_FILENO) && t > 0) {
    const int width = 40, filled = int(width * d / t);
    std::printf("[%s%s] %.0f/%.0f\n", std::string(size_t(filled), '#').c_str(),
                std::string(size_t(width - filled), '.').c_str(), d, t);
  } else {
    std::printf("done %.0f of %.0f\n", d, t);
  }
  std::printf("ETA %s s; checks: alpha spread %s°, accel spread %s / %s / %s\n", Number(o, "eta_s", "{:.0f}").c_str(),
              Number(o, "alpha_spread_deg", "{:.2e}").c_str(), Number(o, "a1_spread", "{:.2e}").c_str(),
              Number(o, "a2_spread", "{:.2e}").c_str(), Number(o, "a3_spread", "{:.2e}").c_str());
  if (Number(o, "consistency_ratio", "{:.3f}") != "-")
    std::printf("consistency: sigma_min / sigma = %s (<= 1: the data fit the model within sigma)\n",
                Number(o, "consistency_ratio", "{:.3f}").c_str());
  if (!Text(o, "last_error").empty()) std::printf("last error: %s\n", Text(o, "last_error").c_str());
  return run::kExitOk;
}

}  // namespace standcal::cli
