// `standcal history --data-dir DIR --block SERIAL [--json] [--svg FILE]`: a
// block's registered calibrations over time (docs/calibration.md §6).
#include <cctype>
#include <cstdio>

#include "cli.hpp"
#include "command_line.hpp"
#include "standcal/common/atomic_file.hpp"
#include "standcal/report/block_history.hpp"

namespace standcal::cli {

namespace {

// A file name from a serial: letters, digits, '.', '-', '_' kept, others '_'.
std::string SafeName(const std::string& s) {
  std::string out;
  for (char c : s) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_') ? c : '_';
  return out.empty() || out[0] == '.' ? "_" + out : out;
}

}  // namespace

int HistoryCommand(const HistoryArgs& args) {
  const std::string &data_dir = args.data_dir, &block = args.block;
  std::string svg_file = args.svg;
  const bool json = args.json;
  if (data_dir.empty() || block.empty()) return UsageError("history", "--data-dir and --block are required");
  auto registry = store::BlockRegistry::Open(data_dir, store::BlockRegistry::Mode::kReadOnly);
  if (!registry.ok()) {
    std::fprintf(stderr, "standcal history: %s\n", registry.error().message.c_str());
    return run::kExitFailed;
  }
  auto runs = registry->Runs(block);
  if (!runs.ok()) {
    std::fprintf(stderr, "standcal history: %s\n", runs.error().message.c_str());
    return run::kExitFailed;
  }
  if (runs->empty()) {
    std::string known;
    if (auto blocks = registry->Blocks(); blocks.ok())
      for (const std::string& b : blocks.value()) known += (known.empty() ? "" : ", ") + b;
    std::fprintf(stderr, "standcal history: no registered run of block '%s' in %s (registered blocks: %s)\n",
                 block.c_str(), registry->file().c_str(), known.empty() ? "none" : known.c_str());
    return run::kExitFailed;
  }
  const report::BlockHistory history = report::AnalyseBlockHistory(block, std::move(runs).value());
  if (svg_file.empty()) svg_file = "history-" + SafeName(block) + ".svg";
  const Status svg_written = WriteFileAtomically(svg_file, report::HistorySvg(history));
  if (json)
    std::fputs(report::HistoryJson(history).c_str(), stdout);
  else
    std::printf("%s\nfigure: %s\n", report::HistoryTable(history).c_str(),
                svg_written.ok() ? svg_file.c_str() : "not written");
  if (!svg_written.ok()) {
    std::fprintf(stderr, "standcal history: %s\n", svg_written.error().message.c_str());
    return run::kExitFailed;
  }
  return run::kExitOk;
}

}  // namespace standcal::cli
