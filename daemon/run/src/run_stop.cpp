#include "run_stop.hpp"

#include <spdlog/spdlog.h>

#include "move.hpp"

namespace standcal::run {

Error StoppedError(const RunProgress& progress) {
  const RunSummary& r = progress.summary;
  return MakeError(r.state == store::RunState::kAborted ? Error::Code::kCancelled
                   : r.resumable                        ? Error::Code::kNotConnected
                                                        : Error::Code::kFatal,
                   r.message);
}

Error SafeStop(RunSession& s, RunProgress& progress, const std::string& reason, StopKind kind) {
  progress.stopped = true;
  std::string axes = "axes stopped (never connected)";
  store::EventLevel axes_level = store::EventLevel::kInfo;
  if (s.HasDevices()) {  // axes first
    if (auto st = StopAxes(s); st.ok()) {
      axes = "axes stopped";
    } else {
      axes = "could not command the axes to stop: " + st.error().message;
      axes_level = store::EventLevel::kError;
    }
  }
  const store::RunState state = kind == StopKind::kAborted  ? store::RunState::kAborted
                                : kind == StopKind::kFailed ? store::RunState::kFailed
                                                            : store::RunState::kRunning;
  std::string message = reason;
  if (kind == StopKind::kResumable && s.store) {
    auto done = s.store->CompletedPositions();
    message += "; the run is kept: start again with the same data directory to continue it" +
               (done.ok() ? " (" + std::to_string(done->size()) + " of " +
                                std::to_string(progress.summary.positions_total) + " positions measured are reused)"
                          : std::string());
  }
  progress.summary.state = state;
  progress.summary.resumable = kind == StopKind::kResumable;
  progress.summary.message = message;
  if (s.store) {
    // A resumable run keeps state running; its failure_reason says why it stopped.
    if (auto st = s.store->MarkState(state, message); !st.ok())
      spdlog::error("cannot record the run's state in the store: {}", st.error().message);
    s.Log(kind == StopKind::kResumable ? store::EventLevel::kWarning : store::EventLevel::kError, message);
    s.Log(axes_level, axes);
  } else {
    spdlog::error("{}", message);
    if (axes_level == store::EventLevel::kError) spdlog::error("{}", axes);
  }
  s.SetPhase(kind == StopKind::kAborted  ? control::RunPhase::kAborted
             : kind == StopKind::kFailed ? control::RunPhase::kFailed
                                         : control::RunPhase::kStopping,
             message);
  return StoppedError(progress);
}

Error StopForRequest(RunSession& s, RunProgress& progress) {
  if (progress.stopped) return StoppedError(progress);
  if (s.commands.abort_requested()) {
    const std::string why = s.commands.abort_reason();
    return SafeStop(s, progress, "aborted by the operator" + (why.empty() ? std::string() : ": " + why),
                    StopKind::kAborted);
  }
  return SafeStop(s, progress, "stopped by a signal", StopKind::kResumable);
}

}  // namespace standcal::run
