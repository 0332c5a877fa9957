#pragma once
// Ending a run safely: the axes stopped first (insisted on), the state and
// the reason in the store, the status and systemd told. A run stopped for a
// passing cause stays unfinished, so the next start continues it.
#include <string>

#include "run_session.hpp"

namespace standcal::run {

// How a run ends when it cannot go on.
enum class StopKind {
  kFailed,     // state failed: a person must look (e-stop, a fault that stays, inconsistent data)
  kAborted,    // state aborted: the operator's abort
  kResumable,  // state stays running: a signal, a link or port lost longer than run.io_recovery_s
};

void SafeStop(RunSession& session, const std::string& reason, StopKind kind);
// An abort or a signal arrived: aborted with the operator's reason, or resumable.
void StopForRequest(RunSession& session);

}  // namespace standcal::run
