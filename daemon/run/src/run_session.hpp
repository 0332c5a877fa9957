#pragma once
// What every step of a run shares: the configuration, the store, the
// devices and their clock, the status board and the operator's commands
// (and the control socket); and the services the steps use — the event log
// (store + log), status publishing, the systemd watchdog, stop requests,
// back-off on the run's clock, the step observer, foreground output. No step
// logic here, and none of the run's data: the plan and the progress are the
// loop's (run_state.hpp), passed to the steps that need them.
#include <fmt/format.h>

#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "standcal/run/progress_line.hpp"
#include "standcal/run/run.hpp"

namespace standcal::run {

class RunSession {
 public:
  RunSession(const settings::DaemonConfig& config, const RunContext& context);

  // The run's own copy: an accuracy-driven run sets its σ and dwell here
  // (run_accuracy.hpp) before anything moves.
  settings::DaemonConfig config;
  const RunContext& context;
  control::StatusBoard& board;
  control::CommandQueue& commands;
  std::unique_ptr<control::ControlServer> server;
  std::unique_ptr<store::RunStore> store;
  Hardware hardware;  // empty until the devices are made

  bool HasDevices() const { return hardware.turntable && hardware.block; }
  drivers::Turntable& turntable() { return *hardware.turntable; }
  drivers::AccelerometerBlock& block() { return *hardware.block; }
  WallClock& clock() { return hardware.clock ? *hardware.clock : steady_; }
  TimeBase time() const { return hardware.time; }

  // An event in the store (if open) and the log; a warning also becomes the
  // status' last_error, so `standcal status` shows what the log says.
  void Log(store::EventLevel level, const std::string& text);
  void Warn(const std::string& text) { Log(store::EventLevel::kWarning, text); }
  void SetPhase(control::RunPhase phase, const std::string& text);
  // The status board's device statistics and updated_utc, now (also while a
  // step is recovering, so status never freezes).
  void PublishDevices();
  // Feeds the watchdog and refreshes updated_utc; cheap enough to call from
  // a driver's wait hook.
  void Heartbeat();
  // An abort or a signal is pending.
  bool StopWanted() const;
  // Waits `d` of wall time on the run's clock unless a stop arrives (false then).
  bool Backoff(WallSeconds d);
  // The observer (RunContext::on_step).
  void Step(RunStep step, int position) {
    if (context.on_step) context.on_step(step, position);
  }
  // Foreground output; the format is checked at compile time (fmt).
  template <typename... Args>
  void Print(fmt::format_string<Args...> format, Args&&... args) {
    if (!context.foreground) return;
    progress_.Clear();
    const std::string text = fmt::format(format, std::forward<Args>(args)...);
    std::fwrite(text.data(), 1, text.size(), stdout);
    std::fflush(stdout);
  }

 private:
  control::StatusBoard own_board_;
  control::CommandQueue own_commands_;
  SteadyWallClock steady_;
  WallTime last_heartbeat_{};
  ProgressLine progress_;
  WallTime started_;
};

}  // namespace standcal::run
