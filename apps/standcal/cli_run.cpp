// `standcal run --config FILE --data-dir DIR [--socket PATH]`: one
// calibration run in the foreground; an unfinished run in DIR is continued.
#include <cstdio>

#include "cli.hpp"
#include "run_setup.hpp"
#include "standcal/hardware/hardware.hpp"
#include "standcal/run/run.hpp"

namespace standcal::cli {

int RunCommand(const CommandArgs& args) {
  auto setup = PrepareRun("run", args, false);
  if (!setup.ok()) {
    std::fprintf(stderr, "standcal run: %s\n", setup.error().message.c_str());
    return ExitCodeOf(setup.error());
  }
  run::RunContext ctx;
  ctx.data_dir = setup->data_dir;
  ctx.foreground = true;
  ctx.stop_requested = &StopRequested();
  ctx.make_hardware = hardware::MakeHardware;
  control::Notifier notifier = control::Notifier::FromEnvironment();
  ctx.notifier = &notifier;
  const run::RunSummary summary = run::ExecuteRun(setup->config, ctx);
  (void)notifier.NotifyStopping(summary.BriefReport());  // no systemd listening is not an error
  std::printf("\n%s\n", summary.BriefReport().c_str());
  return summary.completed ? run::kExitOk : run::kExitFailed;
}

}  // namespace standcal::cli
