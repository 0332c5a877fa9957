#include "run_control.hpp"

#include "move.hpp"
#include "report_now.hpp"
#include "run_stop.hpp"

namespace standcal::run {

namespace {

void Pause(RunSession& s, const control::ControlCommand& cmd) {
  if (auto st = StopAxes(s); !st.ok()) s.Warn("pause: could not command the axes to stop: " + st.error().message);
  if (auto st = s.store->MarkState(store::RunState::kPaused); !st.ok())
    s.Warn("pause: cannot mark the run paused in the store: " + st.error().message);
  s.Log(store::EventLevel::kInfo, "paused by the operator" + (cmd.reason.empty() ? "" : ": " + cmd.reason));
  s.SetPhase(control::RunPhase::kPaused, "paused");
}

void Resume(RunSession& s) {
  if (auto st = s.store->MarkState(store::RunState::kRunning); !st.ok())
    s.Warn("resume: cannot mark the run running in the store: " + st.error().message);
  s.Log(store::EventLevel::kInfo, "resumed by the operator");
  // A failure here is not final: the next move enables the axes again or
  // reports why it cannot (move.cpp).
  if (auto st = s.turntable().Enable(); !st.ok()) s.Warn("enable after resume: " + st.error().message);
}

}  // namespace

Status HandleCommands(RunSession& s, const RunPlan& run, RunProgress& progress) {
  bool paused = false;
  while (true) {
    if (s.StopWanted()) return StopForRequest(s, progress);
    std::optional<control::ControlCommand> cmd = s.commands.TryPop();
    if (!cmd && paused) {
      // Interruptible wait: a command, an abort or a signal ends it at once.
      (void)SleepUnless(s.clock(), WallSeconds(0.2), [&] {
        s.Heartbeat();
        return s.commands.size() > 0 || s.StopWanted();
      });
      continue;
    }
    if (cmd) {
      if (cmd->kind == control::ControlCommandKind::kPause && !paused) {
        paused = true;
        Pause(s, *cmd);
      } else if (cmd->kind == control::ControlCommandKind::kResume && paused) {
        paused = false;
        Resume(s);
      } else if (cmd->kind == control::ControlCommandKind::kReport) {
        const Result<std::string> dir = WriteReportNow(s, run, progress.remeasured_for_consistency);
        if (dir.ok()) {
          progress.report_current = true;
          s.Log(store::EventLevel::kInfo, "report written on request: " + dir.value());
        } else {
          s.Warn(dir.error().message);
        }
      }
      continue;  // drain what is queued before measuring
    }
    return OkStatus();
  }
}

}  // namespace standcal::run
