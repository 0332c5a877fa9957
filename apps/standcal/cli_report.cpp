// `standcal report [RUN-DIR | RUN-ID --data-dir DIR]`: a run's report files
// rewritten from its store (the newest run in DIR without an argument).
#include <cstdio>
#include <filesystem>

#include "cli.hpp"
#include "command_line.hpp"
#include "standcal/run/exit_codes.hpp"
#include "standcal/run/stored_run.hpp"
#include "standcal/store/run_store.hpp"

namespace standcal::cli {

namespace fs = std::filesystem;

int ReportCommand(const CommandArgs& a) {
  std::string dir = a.run;
  if (dir.empty() || !fs::exists(dir)) {
    if (a.data_dir.empty()) return UsageError("report", "give a run directory, or a run id with --data-dir DIR");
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

}  // namespace standcal::cli
