#pragma once
// Ending a run safely: the axes stopped first (insisted on), the state and
// the reason in the store, the status and systemd told. A run stopped for a
// passing cause stays unfinished, so the next start continues it.
#include <string>

#include "run_session.hpp"
#include "run_state.hpp"

namespace standcal::run {

// How a run ends when it cannot go on.
enum class StopKind {
  kFailed,     // state failed: a person must look (e-stop, a fault that stays, inconsistent data)
  kAborted,    // state aborted: the operator's abort
  kResumable,  // state stays running: a signal, a link or port lost longer than run.io_recovery_s
};

// The run's stop as an error, for the step that stopped to return: the
// summary's message; the code says only how the run ended (kCancelled:
// aborted, kNotConnected: resumable, kFatal: failed).
Error StoppedError(const RunProgress& progress);

// Sets progress.stopped and progress.summary (state, resumable, message);
// returns StoppedError.
Error SafeStop(RunSession& session, RunProgress& progress, const std::string& reason, StopKind kind);
// An abort or a signal arrived: aborted with the operator's reason, or
// resumable. An error as SafeStop's (the summary's, if the run had stopped already).
Error StopForRequest(RunSession& session, RunProgress& progress);

}  // namespace standcal::run
