#pragma once
// The `standcal` command line: every command, its options and its help text,
// defined once (command_line.cpp, with CLI11); main.cpp dispatches what it
// parsed. `standcal --help` lists the commands, `standcal COMMAND --help`
// (or -h) one command's options.
#include <optional>
#include <string>
#include <vector>

#include "command_args.hpp"

namespace standcal::cli {

struct CommandLine {
  // "plan", "run", ..., "queue", "queue pause", "queue resume", "version".
  std::string command;
  CommandArgs common;  // run, daemon, status, pause, resume, abort, report
  QueueArgs queue;     // submit, queue, cancel
  PlanArgs plan;
  ApplyArgs apply;
  HistoryArgs history;
  std::vector<std::string> run_dirs;  // calibration RUN-DIR (its command wants exactly one)
};

// The command to run, or, when `line` is empty, the exit code after the help
// (0) or a usage error (run::kExitUsage) was printed.
struct ParsedCommandLine {
  std::optional<CommandLine> line;
  int exit_code = 0;
};

ParsedCommandLine ParseCommandLine(int argc, const char* const* argv);

// "standcal COMMAND SYNOPSIS", e.g. "standcal cancel ID [--socket PATH | --data-dir DIR]".
std::string SynopsisOf(const std::string& command);

// Prints "standcal COMMAND: WHY" and the command's synopsis to stderr; returns
// run::kExitUsage. `command` as in CommandLine::command.
int UsageError(const std::string& command, const std::string& why);

}  // namespace standcal::cli
