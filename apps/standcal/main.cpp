// standcal: calibration of an accelerometer block on a two-axis stand.
// command_line.cpp defines and parses the command line; this runs the command.
#include <cstdio>

#include "cli.hpp"
#include "command_line.hpp"
#include "standcal/version.hpp"

int main(int argc, char** argv) {
  namespace cli = standcal::cli;
  const cli::ParsedCommandLine parsed = cli::ParseCommandLine(argc, argv);
  if (!parsed.line) return parsed.exit_code;
  const cli::CommandLine& l = *parsed.line;
  const std::string& command = l.command;
  if (command == "plan") return cli::PlanCommand(l.plan);
  if (command == "run") return cli::RunCommand(l.common);
  if (command == "daemon") return cli::DaemonCommand(l.common);
  if (command == "status" || command == "pause" || command == "resume" || command == "abort")
    return cli::ControlSocketCommand(command, l.common);
  if (command == "submit") return cli::SubmitCommand(l.queue);
  if (command == "queue") return cli::QueueCommand("", l.queue);
  if (command == "queue pause") return cli::QueueCommand("pause", l.queue);
  if (command == "queue resume") return cli::QueueCommand("resume", l.queue);
  if (command == "cancel") return cli::CancelCommand(l.queue);
  if (command == "report") return cli::ReportCommand(l.common);
  if (command == "calibration") return cli::CalibrationCommand(l.run_dirs);
  if (command == "apply") return cli::ApplyCommand(l.apply);
  if (command == "history") return cli::HistoryCommand(l.history);
  if (command == "version") {
    std::printf("standcal %s\n", standcal::kVersion);
    return 0;
  }
  // A command defined in command_line.cpp and not dispatched here.
  std::fprintf(stderr, "standcal: command '%s' is not implemented\n", command.c_str());
  return standcal::run::kExitFailed;
}
