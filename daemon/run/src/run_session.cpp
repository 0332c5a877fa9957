#include "run_session.hpp"

#include <spdlog/spdlog.h>

namespace standcal::run {

RunSession::RunSession(const settings::DaemonConfig& c, const RunContext& ctx)
    : config(c),
      context(ctx),
      board(ctx.status ? *ctx.status : own_board_),
      commands(ctx.commands ? *ctx.commands : own_commands_),
      progress_(ctx.foreground && ProgressLine::StdoutIsTerminal()),
      started_(steady_.Now()) {}

void RunSession::Log(store::EventLevel level, const std::string& text) {
  if (store)
    if (auto s = store->AddEvent(level, text); !s.ok())
      spdlog::error("cannot record an event in the store: {}", s.error().message);
  if (level != store::EventLevel::kInfo) progress_.Clear();  // the log line starts on a clean line
  if (level == store::EventLevel::kError)
    spdlog::error("{}", text);
  else if (level == store::EventLevel::kWarning)
    spdlog::warn("{}", text);
  else
    spdlog::info("{}", text);
  if (level == store::EventLevel::kWarning || level == store::EventLevel::kError) {
    board.Update([&](control::StatusSnapshot& s) { s.last_error = text; });
    PublishDevices();
  }
}

void RunSession::PublishDevices() {
  const bool devices = HasDevices();
  board.Update([&](control::StatusSnapshot& s) {
    s.updated_utc = store::UtcNowIso8601();
    if (devices) {
      s.turntable = hardware.turntable->Stats();
      s.block = hardware.block->Stats();
    }
  });
}

void RunSession::SetPhase(control::RunPhase phase, const std::string& text) {
  board.Update([&](control::StatusSnapshot& s) {
    s.phase = phase;
    if (phase == control::RunPhase::kFailed || phase == control::RunPhase::kAborted) s.last_error = text;
  });
  PublishDevices();
  progress_.Show(board.Get(), steady_.Since(started_));
  if (context.notifier)
    if (auto s = context.notifier->SetStatus(std::string(ToString(phase)) + ": " + text); !s.ok())
      spdlog::warn("systemd status: {}", s.error().message);
  Heartbeat();
}

void RunSession::Heartbeat() {
  if (context.notifier)
    if (auto s = context.notifier->KickWatchdogIfDue(); !s.ok())
      spdlog::warn("systemd watchdog: {}", s.error().message);
  // updated_utc at most every 0.2 s of wall time: this runs in tight loops.
  const WallTime now = clock().Now();
  if (now < last_heartbeat_ + WallSeconds(0.2)) return;
  last_heartbeat_ = now;
  board.Update([&](control::StatusSnapshot& s) { s.updated_utc = store::UtcNowIso8601(); });
}

bool RunSession::StopWanted() const {
  return commands.abort_requested() || (context.stop_requested && context.stop_requested->load());
}

bool RunSession::Backoff(WallSeconds d) {
  return SleepUnless(clock(), d, [this] {
    Heartbeat();
    return StopWanted();
  });
}

}  // namespace standcal::run
