// `standcal history --data-dir DIR --block SERIAL [--json] [--svg FILE]`: a
// block's registered calibrations over time (docs/calibration.md §6).
#include <cctype>
#include <cstdio>

#include "cli.hpp"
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

int HistoryCommand(const std::vector<std::string>& args) {
  constexpr const char* kUsage =
      "usage: standcal history --data-dir DIR --block SERIAL [--json] [--svg FILE]\n"
      "  one row per registered run of the block; writes FILE (default history-SERIAL.svg)\n";
  std::string data_dir, block, svg_file;
  bool json = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--json") {
      json = true;
      continue;
    }
    std::string* into = args[i] == "--data-dir" ? &data_dir
                        : args[i] == "--block"  ? &block
                        : args[i] == "--svg"    ? &svg_file
                                                : nullptr;
    if (!into || i + 1 >= args.size()) {
      std::fprintf(stderr, "standcal history: %s\n%s",
                   into ? (args[i] + " needs a value").c_str() : ("unknown argument '" + args[i] + "'").c_str(),
                   kUsage);
      return run::kExitUsage;
    }
    *into = args[++i];
  }
  if (data_dir.empty() || block.empty()) {
    std::fprintf(stderr, "standcal history: --data-dir and --block are required\n%s", kUsage);
    return run::kExitUsage;
  }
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
