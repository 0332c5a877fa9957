// The run: plan → for each position move, settle, acquire, check, store →
// estimate → report (run.hpp says which file holds which step). This file
// only puts them in order and ends every run in a safe state: it never
// throws, and whatever happens the axes are stopped, the run is marked with a
// reason people understand and everything measured so far stays in the store.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>

#include "move.hpp"
#include "position_sequencer.hpp"
#include "report_now.hpp"
#include "run_conclusion.hpp"
#include "run_control.hpp"
#include "run_plan.hpp"
#include "run_session.hpp"
#include "run_state.hpp"
#include "run_stop.hpp"

namespace standcal::run {

namespace {

namespace fs = std::filesystem;

void StartControl(RunSession& s) {
  if (!s.context.control_socket) return;
  settings::ControlSocketOptions options = s.config.control;
  if (!s.config.control_configured && s.context.foreground) {
    // A foreground run talks to its own user: socket beside the data, no group.
    std::error_code ec;
    options.socket_path = (fs::absolute(s.context.data_dir, ec) / "control.sock").string();
    options.group.clear();
  }
  s.server = std::make_unique<control::ControlServer>(options, s.board, s.commands);
  if (auto st = s.server->Start(); !st.ok()) {
    s.Warn("control socket unavailable (" + st.error().message + "); the run continues without it");
    s.server.reset();
  }
}

// The devices, connected. A link that cannot be established is a passing
// cause (the run stays to be continued); a stand that refuses is not. An
// error: SafeStop has run (its error).
Status StartHardware(RunSession& s, RunProgress& progress) {
  s.Step(RunStep::kConnect, -1);
  if (!s.context.make_hardware) {
    return SafeStop(s, progress, "hardware: no device maker (RunContext::make_hardware)", StopKind::kFailed);
  }
  auto made = s.context.make_hardware(s.config, s.store->run_dir());
  if (!made.ok()) {
    return SafeStop(s, progress, "hardware: " + made.error().message, StopKind::kFailed);
  }
  s.hardware = std::move(made).value();
  s.Log(store::EventLevel::kInfo, s.hardware.description);
  s.turntable().SetAbortCheck([&s] {
    s.Heartbeat();
    return s.StopWanted();
  });
  if (auto st = ConnectHardware(s.hardware); !st.ok()) {
    // Only a link that cannot be made (or a signal) leaves the run to be
    // continued; a refusal, a protocol error, a fault is for a person.
    const Error::Code code = st.error().code;
    const bool passing = IsLinkError(code) || code == Error::Code::kCancelled;
    return SafeStop(s, progress, "hardware: " + st.error().message, passing ? StopKind::kResumable : StopKind::kFailed);
  }
  s.Log(store::EventLevel::kInfo, "connected: " + s.turntable().Describe() + "; " + s.block().Describe());
  if (s.context.notifier)
    if (auto st = s.context.notifier->NotifyReady("run " + progress.summary.run_id + ": connected"); !st.ok())
      spdlog::warn("systemd notify: {}", st.error().message);
  return OkStatus();
}

// `run`: the plan step's, filled here (the run's end reports with it).
void RunSteps(RunSession& s, RunPlan& run, RunProgress& progress) {
  const Status opened = OpenOrCreateRun(s, run);
  // The run's id once it was created or opened, also when its stored positions were unreadable.
  if (!run.run_id.empty()) {
    progress.summary.run_id = run.run_id;
    progress.summary.run_dir = run.run_dir;
  }
  if (!opened.ok()) {
    progress.summary.message = opened.error().message;
    return;
  }
  progress.summary.positions_total = int(run.planned.size());
  progress.summary.positions_resumed = run.positions_resumed;
  // The plan and its predicted bench time, before the first move (bench_time.hpp).
  // With verification positions the prediction covers them too.
  const estimator::Plan timed = planning::PlanTimedWithVerification(run.plan, run.planned, s.config.plan.motion);
  std::vector<std::string> lines = planning::PlanAndBenchTimeLines(timed, run.provenance);
  if (run.planned.size() > run.plan.positions.size())
    lines.push_back("  of the " + std::to_string(run.planned.size()) + " positions, " +
                    std::to_string(run.planned.size() - run.plan.positions.size()) +
                    " verification positions after the plan's (no estimate uses them; verify.positions)");
  for (const std::string& line : lines) {
    s.Print("{}\n", line);
    s.Log(store::EventLevel::kInfo, line);
  }
  progress.bench = planning::BenchTimer::Resume(s.store->run_dir());
  StartControl(s);
  if (!StartHardware(s, progress).ok()) return;
  if (!MeasureAllPositions(s, run, progress).ok()) return;
  (void)Conclude(s, run, progress);  // an error: stopped, the summary says why
}

void Finish(RunSession& s, const RunPlan& run, RunProgress& progress, WallTime t0, const SteadyWallClock& host) {
  if (s.HasDevices() && !progress.stopped)
    if (auto st = StopAxes(s); !st.ok()) spdlog::error("could not command the axes to stop: {}", st.error().message);
  // Whatever stopped the run, the report shows what the store holds.
  if (s.store && !progress.summary.completed && !progress.report_current)
    if (auto written = WriteReportNow(s, run, progress.remeasured_for_consistency); !written.ok())
      s.Warn(written.error().message);
  if (s.server) s.server->Stop();
  s.hardware = Hardware{};  // devices first, then what they need (the simulator)
  progress.summary.wall_seconds = host.Since(t0).count();
}

}  // namespace

const char* ToString(RunStep step) {
  switch (step) {
    case RunStep::kPlan:
      return "plan";
    case RunStep::kConnect:
      return "connect";
    case RunStep::kMove:
      return "move";
    case RunStep::kSettle:
      return "settle";
    case RunStep::kBlockSettle:
      return "block settle";
    case RunStep::kAcquire:
      return "acquire";
    case RunStep::kCheck:
      return "check";
    case RunStep::kStore:
      return "store";
    case RunStep::kEstimate:
      return "estimate";
    case RunStep::kReport:
      return "report";
  }
  return "?";
}

std::string RunSummary::BriefReport() const {
  return fmt::format("{}: run ", ToString(state)) + run_id +
         fmt::format(", {} positions ({} measured now, {} resumed, {} re-measured, {} failed), {:.1f} s",
                     positions_total, positions_measured_now, positions_resumed, remeasured, failed_positions,
                     wall_seconds) +
         (message.empty() ? "" : "; " + message);
}

RunSummary ExecuteRun(const settings::DaemonConfig& config, const RunContext& context) {
  const SteadyWallClock host;  // the run's own duration, in real seconds
  const WallTime t0 = host.Now();
  if (config.blocks.size() > 1) {
    // Refused before a run exists: nothing is stored, nothing moves.
    RunSummary refused;
    refused.message = fmt::format(
        "{} blocks are configured (blocks:): this version's run measures one block; `standcal plan` computes "
        "the shared plan of all of them (docs/configuration.md, \"Several blocks\")",
        config.blocks.size());
    return refused;
  }
  RunSession s(config, context);
  RunPlan run;
  RunProgress progress;
  try {
    RunSteps(s, run, progress);
  } catch (const std::exception& e) {
    // Nothing should throw; if something does (a library), stop safely.
    if (!progress.stopped)
      (void)SafeStop(s, progress, std::string("internal error: ") + e.what() + "; everything stored so far is kept",
                     StopKind::kFailed);
  } catch (...) {
    if (!progress.stopped)
      (void)SafeStop(s, progress, "internal error (unknown exception); everything stored so far is kept",
                     StopKind::kFailed);
  }
  try {
    Finish(s, run, progress, t0, host);
  } catch (...) {
    spdlog::error("internal error while finishing the run");
  }
  return progress.summary;
}

}  // namespace standcal::run
