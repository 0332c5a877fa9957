#include "command_line.hpp"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <regex>

#include "standcal/run/exit_codes.hpp"
#include "standcal/version.hpp"

namespace standcal::cli {

namespace {

// One command: what follows "standcal NAME" in its synopsis, and what it does.
// The synopsis heads the command's --help, its line in `standcal --help` and
// its usage errors (tests/apps checks that it names every option).
struct CommandSpec {
  const char* name;
  const char* synopsis;
  const char* summary;
};

constexpr CommandSpec kCommands[] = {
    {"", "COMMAND [options]", ""},
    {"plan", "--config FILE --out DIR [--solver fast|clp|ipopt] [--union] [--data-dir DIR]",
     "the plan `run` of FILE measures (its defaults and plan cache): DIR/plan.yaml,\n"
     "DIR/admissible.svg; --union: the per-target plans' union"},
    {"run", "--config FILE --data-dir DIR [--socket PATH]",
     "a calibration run in the foreground (continues an unfinished run in DIR)"},
    {"daemon", "--config FILE [--data-dir DIR] [--socket PATH] [--once]",
     "the systemd service: works through its run queue and stays up (sd_notify, watchdog,\n"
     "journal logging); FILE's own run is queued when the queue is empty; --once: exit when\n"
     "nothing is pending, with the last run's exit code"},
    {"status", "[--json] [--socket PATH | --data-dir DIR | --config FILE]",
     "a running run's state: position i of N, checks, ETA (idle: see `standcal queue`)"},
    {"pause", "[--reason TEXT] [--json] [--socket PATH | --data-dir DIR | --config FILE]",
     "pause a running run (it stays resumable)"},
    {"resume", "[--reason TEXT] [--json] [--socket PATH | --data-dir DIR | --config FILE]", "resume a paused run"},
    {"abort", "[--reason TEXT] [--json] [--socket PATH | --data-dir DIR | --config FILE]",
     "abort a running run (its data are kept)"},
    {"submit", "--config FILE [--repeat N] [--socket PATH | --data-dir DIR]",
     "queue N runs (1..100) of FILE in the daemon"},
    {"queue", "[--json] [--socket PATH | --data-dir DIR]",
     "the daemon's queue: pending, running, finished with end state, run id, reason"},
    {"queue pause", "[--reason TEXT] [--socket PATH | --data-dir DIR]",
     "pause the daemon's queue: the running item finishes; no new one starts"},
    {"queue resume", "[--socket PATH | --data-dir DIR]", "resume the daemon's queue"},
    {"cancel", "ID [--socket PATH | --data-dir DIR]",
     "cancel a pending item, or abort the running one (reason \"cancelled\")"},
    {"report", "[RUN-DIR | RUN-ID --data-dir DIR]",
     "(re)write a run's report from its store (without an argument: the newest run in DIR)"},
    {"calibration", "RUN-DIR",
     "(re)write a completed run's calibration.yaml from its store; register it in the block history"},
    {"apply", "--calibration FILE [--in CSV] [--out CSV]",
     "compensate raw readings (a1,a2,a3 or a1_counts,..) with a calibration file"},
    {"history", "--data-dir DIR --block SERIAL [--json] [--svg FILE]",
     "a block's registered calibrations over time; flags runs that disagree"},
    {"version", "", "print the version (also `standcal --version`)"},
};

const CommandSpec& SpecOf(const std::string& command) {
  for (const CommandSpec& c : kCommands)
    if (command == c.name) return c;
  return kCommands[0];
}

// "queue pause" for that subcommand, "" for the program itself.
std::string PathOf(const CLI::App* app) {
  std::string path;
  for (; app != nullptr && app->get_parent() != nullptr; app = app->get_parent())
    path = app->get_name() + (path.empty() ? "" : " " + path);
  return path;
}

// `text` with each line after the first indented by `spaces`.
std::string Indented(std::string text, std::size_t spaces) {
  for (std::size_t at = text.find('\n'); at != std::string::npos; at = text.find('\n', at + 1))
    text.insert(at + 1, spaces, ' ');
  return text;
}

// The help layout: "usage: standcal NAME SYNOPSIS" on top, and in a command
// list each command with its synopsis and, indented below, its summary.
class HelpFormatter : public CLI::Formatter {
 public:
  std::string make_description(const CLI::App* app) const override {
    return app->get_parent() == nullptr ? app->get_description() + "\n\n" : "";
  }
  std::string make_usage(const CLI::App* app, std::string) const override {
    const std::string path = PathOf(app);
    return "usage: " + SynopsisOf(path) + "\n" + (path.empty() ? "" : "  " + Indented(SpecOf(path).summary, 2) + "\n");
  }
  std::string make_subcommand(const CLI::App* sub) const override {
    const std::string path = PathOf(sub);
    std::string out = "  " + SynopsisOf(path).substr(std::string("standcal ").size()) + "\n";
    out += "        " + Indented(SpecOf(path).summary, 8) + "\n";
    for (const CLI::App* child : sub->get_subcommands({})) out += make_subcommand(child);
    return out;
  }
};

constexpr const char* kIgnored = "Accepted for compatibility, no effect";

// The whole command line, bound to `line`; lives only while it is parsed.
class Definition {
 public:
  Definition() {
    app_.formatter(std::make_shared<HelpFormatter>());
    app_.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);  // the last one counts
    // Whatever no command defines is collected, then refused in the
    // command's own words (Refusal).
    app_.allow_extras();
    app_.require_subcommand(0, 1);  // a later command name is an argument, not a second command
    app_.group("Commands");
    app_.add_flag("--version", version_, "print the version");
    app_.footer(
        "`standcal COMMAND --help` lists a command's options. Exit codes: 0 success, 1 the work failed,\n"
        "2 bad command line or configuration (docs/daemon.md).");
    Plan();
    RunAndDaemon();
    for (const char* name : {"status", "pause", "resume", "abort"}) Control(name);
    Queue();
    Report();
    Apply();
    History();
    Command("version");
  }

  CLI::App& app() { return app_; }
  CommandLine& line() { return line_; }
  bool version() const { return version_; }

 private:
  CLI::App* Command(const char* name, CLI::App* parent = nullptr) {
    const std::string path = parent ? parent->get_name() + " " + name : std::string(name);
    CLI::App* sub = (parent ? parent : &app_)->add_subcommand(name, SpecOf(path).summary);
    sub->footer("");
    return sub;
  }
  static CLI::Option* Text(CLI::App* app, const char* flag, std::string& into, const char* type, const char* help) {
    return app->add_option(flag, into, help)->type_name(type);
  }
  void Ignore(CLI::App* app, const char* flag, bool takes_value) {
    if (takes_value)
      app->add_option(flag, ignored_text_, "ignored")->type_name("VALUE")->group(kIgnored);
    else
      app->add_flag(flag, ignored_flag_, "ignored")->group(kIgnored);
  }

  void Plan() {
    CLI::App* sub = Command("plan");
    PlanArgs& a = line_.plan;
    Text(sub, "--config", a.config, "FILE", "the run configuration (required)");
    Text(sub, "--out", a.out_dir, "DIR", "where plan.yaml and admissible.svg go (required)");
    Text(sub, "--solver", a.solver, "fast|clp|ipopt",
         "the LP solver of the per-target plans (default: the file's solver.kind, fast)")
        ->check(CLI::Validator(
            [](std::string& s) {
              return s == "fast" || s == "clp" || s == "ipopt" ? std::string()
                                                               : "expected fast, clp or ipopt, got '" + s + "'";
            },
            ""));
    sub->add_flag("--union", a.union_plan,
                  "the per-target plans' union (every target on its own optimal plan; the paper's plan)");
    Text(sub, "--data-dir", a.data_dir, "DIR", "the run's data directory: its plan cache is DIR/plan-cache");
    sub->footer(
        "Computes the plan `standcal run --config FILE` measures (the run's defaults: a joint plan, quick\n"
        "search, unless `plan:` says otherwise; the run's plan cache: store.plan_cache_dir, or DIR/plan-cache\n"
        "of --data-dir or store.data_dir) and writes DIR/plan.yaml and DIR/admissible.svg.");
  }

  void RunAndDaemon() {
    for (const char* name : {"run", "daemon"}) {
      CLI::App* sub = Command(name);
      CommandArgs& a = line_.common;
      const bool daemon = std::string(name) == "daemon";
      Text(sub, "--config", a.config, "FILE", "the run configuration (required)");
      Text(sub, "--data-dir", a.data_dir, "DIR",
           daemon ? "the data directory (default: store.data_dir)" : "the data directory (required)");
      Text(sub, "--socket", a.socket, "PATH", "the control socket, over control.socket_path");
      if (daemon) sub->add_flag("--once", a.once, "exit when nothing is pending, with the last run's exit code");
      Ignore(sub, "--reason", true);
      Ignore(sub, "--json", false);
    }
  }

  void Control(const char* name) {
    CLI::App* sub = Command(name);
    CommandArgs& a = line_.common;
    const bool status = std::string(name) == "status";
    sub->add_flag("--json", a.json, "print the reply as it came (JSON)");
    if (status)
      Ignore(sub, "--reason", true);
    else
      Text(sub, "--reason", a.reason, "TEXT", "why (recorded with the run)");
    Text(sub, "--socket", a.socket, "PATH", "the control socket");
    Text(sub, "--data-dir", a.data_dir, "DIR", "the run's data directory: its socket is DIR/control.sock");
    Text(sub, "--config", a.config, "FILE", "the run's configuration: its control.socket_path");
    Ignore(sub, "--once", false);
  }

  void Socket(CLI::App* sub, QueueArgs& a) {
    Text(sub, "--socket", a.socket, "PATH", "the daemon's control socket");
    Text(sub, "--data-dir", a.data_dir, "DIR", "the daemon's data directory: its socket is DIR/control.sock");
  }

  void Queue() {
    QueueArgs& a = line_.queue;
    CLI::App* submit = Command("submit");
    Text(submit, "--config", a.config, "FILE", "the run configuration (required)");
    Text(submit, "--repeat", a.repeat, "N", "how many runs of it (1..100; default 1)");
    Socket(submit, a);
    Ignore(submit, "--reason", true);
    Ignore(submit, "--json", false);

    CLI::App* queue = Command("queue");
    queue->add_flag("--json", a.json, "print the daemon's reply as it came (JSON)");
    Socket(queue, a);
    Ignore(queue, "--repeat", true);
    for (const char* verb : {"pause", "resume"}) {
      CLI::App* sub = Command(verb, queue);
      sub->fallthrough();  // `queue pause --json` as `queue --json pause`
      if (std::string(verb) == "pause") Text(sub, "--reason", a.reason, "TEXT", "why (shown in the queue)");
      Socket(sub, a);
    }

    CLI::App* cancel = Command("cancel");
    cancel->add_option("ID", a.positional, "the item's ID (`standcal queue` lists them)")
        ->type_name("")
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
    Socket(cancel, a);
    Ignore(cancel, "--config", true);
    Ignore(cancel, "--reason", true);
    Ignore(cancel, "--repeat", true);
    Ignore(cancel, "--json", false);
  }

  void Report() {
    CommandArgs& a = line_.common;
    CLI::App* report = Command("report");
    report->add_option("RUN", a.run, "the run's directory, or its run id with --data-dir DIR")->type_name("");
    Text(report, "--data-dir", a.data_dir, "DIR", "the data directory the run id is in (its newest run by default)");
    for (const char* flag : {"--config", "--socket", "--reason"}) Ignore(report, flag, true);
    for (const char* flag : {"--json", "--once"}) Ignore(report, flag, false);

    CLI::App* calibration = Command("calibration");
    calibration->add_option("RUN-DIR", line_.run_dirs, "the completed run's directory")
        ->type_name("")
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  }

  void Apply() {
    ApplyArgs& a = line_.apply;
    CLI::App* sub = Command("apply");
    Text(sub, "--calibration", a.calibration, "FILE", "the calibration file (calibration.yaml; required)");
    Text(sub, "--in", a.in, "CSV", "the readings (default: standard input)");
    Text(sub, "--out", a.out, "CSV", "the compensated readings (default: standard output)");
    sub->footer(
        "CSV with a header; readings in columns a1,a2,a3 (the calibration's unit; a1_mean.. as in\n"
        "positions.csv also work) or a1_counts,a2_counts,a3_counts (raw counts); other columns are\n"
        "copied. Adds f1,f2,f3 (specific force, gravity reads g_model) and f1_bound..f3_bound.");
  }

  void History() {
    HistoryArgs& a = line_.history;
    CLI::App* sub = Command("history");
    Text(sub, "--data-dir", a.data_dir, "DIR", "the data directory (its block_history.sqlite; required)");
    Text(sub, "--block", a.block, "SERIAL", "the block's serial number (required)");
    sub->add_flag("--json", a.json, "print the history as JSON instead of a table");
    Text(sub, "--svg", a.svg, "FILE", "the figure (default history-SERIAL.svg)");
    sub->footer("One row per registered run of the block.");
  }

  CLI::App app_{
      std::string("standcal ") + kVersion + " — guaranteed calibration of an accelerometer block on a two-axis stand",
      "standcal"};
  CommandLine line_;
  bool version_ = false;
  std::string ignored_text_;
  bool ignored_flag_ = false;
};

// The selected command, innermost last (`queue pause`: queue, pause).
std::vector<CLI::App*> Selected(CLI::App& app) {
  std::vector<CLI::App*> chain;
  for (CLI::App* at = &app; !at->get_subcommands().empty();) chain.push_back(at = at->get_subcommands().front());
  return chain;
}

// Why the arguments no command took are refused, in each command's words.
std::string Refusal(const std::string& command, const std::vector<std::string>& extras) {
  const std::string& first = extras.front();
  const bool option = !first.empty() && first[0] == '-';
  if (command == "run" && first == "--once") return "--once is an option of `standcal daemon`";
  if (command.rfind("queue", 0) == 0 && first == "--config") return "--config is an option of submit";
  if (command.rfind("queue", 0) == 0 && first == "--reason") return "--reason goes with `queue pause`";
  if (command == "queue" && !option) return "unknown queue command '" + first + "'; expected pause or resume";
  if (!option && (command == "submit" || command.rfind("queue ", 0) == 0)) return "unexpected argument '" + first + "'";
  if (command == "calibration") return "unexpected arguments starting at '" + first + "'";
  return "unknown argument '" + first + "'";
}

// CLI11's "--config: 1 required FILE missing" as "--config needs a value".
std::string Reworded(const std::string& message) {
  static const std::regex missing_value("^(\\S+): [0-9]+ required .* missing$");
  std::smatch m;
  if (std::regex_match(message, m, missing_value)) return m[1].str() + " needs a value";
  return message;
}

void PrintHelp(CLI::App& app, FILE* to) { std::fputs(app.help().c_str(), to); }

}  // namespace

std::string SynopsisOf(const std::string& command) {
  const char* synopsis = SpecOf(command).synopsis;
  return "standcal" + (command.empty() ? "" : " " + command) + (*synopsis ? std::string(" ") + synopsis : "");
}

int UsageError(const std::string& command, const std::string& why) {
  std::fprintf(stderr, "standcal %s: %s\nusage: %s\n(`standcal %s --help` lists its options)\n", command.c_str(),
               why.c_str(), SynopsisOf(command).c_str(), command.c_str());
  return run::kExitUsage;
}

ParsedCommandLine ParseCommandLine(int argc, const char* const* argv) {
  Definition d;
  CLI::App& app = d.app();
  if (argc < 2) {
    PrintHelp(app, stderr);
    return {std::nullopt, run::kExitUsage};
  }
  if (std::string(argv[1]) == "help") {
    PrintHelp(app, stdout);
    return {std::nullopt, run::kExitOk};
  }
  // CLI11 reports a bad command line by throwing; it ends here, as a value.
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    PrintHelp(app, stdout);  // the innermost command's help
    return {std::nullopt, run::kExitOk};
  } catch (const CLI::ParseError& e) {
    const std::vector<CLI::App*> chain = Selected(app);
    if (chain.empty()) {
      std::fprintf(stderr, "standcal: %s\n\n", Reworded(e.what()).c_str());
      PrintHelp(app, stderr);
      return {std::nullopt, run::kExitUsage};
    }
    return {std::nullopt, UsageError(PathOf(chain.back()), Reworded(e.what()))};
  }
  const std::vector<CLI::App*> chain = Selected(app);
  if (chain.empty()) {
    if (!app.remaining().empty() || !d.version()) {
      const std::string first = app.remaining().empty() ? "" : app.remaining().front();
      std::fprintf(stderr, "standcal: unknown command '%s'\n\n", first.c_str());
      PrintHelp(app, stderr);
      return {std::nullopt, run::kExitUsage};
    }
    d.line().command = "version";
    return {std::move(d.line()), run::kExitOk};
  }
  const std::string command = PathOf(chain.back());
  if (const std::vector<std::string> extras = app.remaining(true); !extras.empty())
    return {std::nullopt, UsageError(command, Refusal(command, extras))};
  d.line().command = command;
  return {std::move(d.line()), run::kExitOk};
}

}  // namespace standcal::cli
