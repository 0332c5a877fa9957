// standcal: calibration of an accelerometer block on a two-axis stand.
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "cli.hpp"
#include "standcal/version.hpp"

namespace {
void Usage(FILE* to) {
  std::fprintf(to,
               "standcal %s — guaranteed calibration of an accelerometer block on a two-axis stand\n\n"
               "usage: standcal COMMAND [options]\n\n"
               "  plan --config FILE --out DIR [--solver fast|clp|ipopt] [--union] [--data-dir DIR]\n"
               "        the plan `run` of FILE measures (its defaults and plan cache): DIR/plan.yaml,\n"
               "        DIR/admissible.svg; --union: the per-target plans' union (plan --help)\n"
               "  run --config FILE --data-dir DIR\n"
               "        a calibration run in the foreground (continues an unfinished run in DIR)\n"
               "  daemon --config FILE [--data-dir DIR] [--socket PATH] [--once]\n"
               "        the systemd service: works through its run queue and stays up (sd_notify, watchdog,\n"
               "        journal logging); FILE's own run is queued when the queue is empty; --once: exit when\n"
               "        nothing is pending, with the last run's exit code\n"
               "  status [--json] | pause | resume | abort [--reason TEXT]\n"
               "        talk to a running run (--socket PATH, --data-dir DIR or --config FILE)\n"
               "  submit --config FILE [--repeat N]\n"
               "        queue N runs (1..100) of FILE in the daemon (--socket PATH or --data-dir DIR)\n"
               "  queue [--json] | queue pause [--reason TEXT] | queue resume\n"
               "        the daemon's queue: pending, running, finished with end state, run id, reason\n"
               "  cancel ID\n"
               "        cancel a pending item, or abort the running one (reason \"cancelled\")\n"
               "  report [RUN-DIR | RUN-ID --data-dir DIR]\n"
               "        (re)write a run's report from its store\n"
               "  calibration RUN-DIR\n"
               "        (re)write a completed run's calibration.yaml from its store; register it in the block history\n"
               "  apply --calibration FILE [--in CSV] [--out CSV]\n"
               "        compensate raw readings (a1,a2,a3 or a1_counts,..) with a calibration file\n"
               "  history --data-dir DIR --block SERIAL [--json] [--svg FILE]\n"
               "        a block's registered calibrations over time; flags runs that disagree\n"
               "  --version   print the version\n",
               standcal::kVersion);
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    Usage(stderr);
    return standcal::run::kExitUsage;
  }
  const std::string command = argv[1];
  const std::vector<std::string> args(argv + 2, argv + argc);
  if (command == "plan") return standcal::cli::PlanCommand(args);
  if (command == "run") return standcal::cli::RunCommand(args);
  if (command == "daemon") return standcal::cli::DaemonCommand(args);
  if (command == "status" || command == "pause" || command == "resume" || command == "abort")
    return standcal::cli::ControlSocketCommand(command, args);
  if (command == "submit") return standcal::cli::SubmitCommand(args);
  if (command == "queue") return standcal::cli::QueueCommand(args);
  if (command == "cancel") return standcal::cli::CancelCommand(args);
  if (command == "report") return standcal::cli::ReportCommand(args);
  if (command == "calibration") return standcal::cli::CalibrationCommand(args);
  if (command == "apply") return standcal::cli::ApplyCommand(args);
  if (command == "history") return standcal::cli::HistoryCommand(args);
  if (command == "--version" || command == "version") {
    std::printf("standcal %s\n", standcal::kVersion);
    return 0;
  }
  if (command == "--help" || command == "-h" || command == "help") {
    Usage(stdout);
    return 0;
  }
  std::fprintf(stderr, "standcal: unknown command '%s'\n\n", command.c_str());
  Usage(stderr);
  return standcal::run::kExitUsage;
}
