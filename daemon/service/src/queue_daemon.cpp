// The queue loop of `standcal daemon` (queue_daemon.hpp says what it does).
#include "standcal/service/queue_daemon.hpp"

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <filesystem>

#include "standcal/control/control_socket.hpp"
#include "standcal/hardware/hardware.hpp"
#include "standcal/run/exit_codes.hpp"
#include "standcal/service/queue_requests.hpp"

namespace standcal::service {

namespace {

namespace fs = std::filesystem;

// How long the idle loop sleeps at most: a submission wakes it at once (the
// condition variable); a signal is seen within this.
constexpr std::chrono::milliseconds kIdleWake{200};

store::QueueItemState EndStateOf(const run::RunSummary& s) {
  if (s.completed || s.state == store::RunState::kCompleted) return store::QueueItemState::kCompleted;
  if (s.state == store::RunState::kAborted) return store::QueueItemState::kAborted;
  return store::QueueItemState::kFailed;
}

std::string RepeatText(const store::QueueItem& item) {
  return "run " + std::to_string(item.repeat_index) + " of " + std::to_string(item.repeat_total);
}

class QueueLoop {
 public:
  QueueLoop(const settings::DaemonConfig& daemon_config, const QueueDaemonContext& ctx, store::RunQueue queue)
      : daemon_config_(daemon_config), ctx_(ctx), queue_(std::move(queue)) {}

  int Run() {
    SubmitOwnRunIfEmpty();
    handler_ = std::make_unique<QueueRequestHandler>(queue_, commands_);
    // Started by hand on a machine without the service's group: the socket
    // is for the invoking user, as a foreground run's (docs/daemon.md §3),
    // rather than no socket at all — `standcal submit` must reach the queue.
    settings::ControlSocketOptions control = daemon_config_.control;
    if (!control.group.empty() && !control::GroupExists(control.group)) {
      spdlog::warn(
          "control.group '{}' does not exist (systemd/standcal.sysusers makes it): the control socket {} "
          "is open to this user (uid {}) and root only",
          control.group, control.socket_path, ::getuid());
      control.group.clear();
    }
    server_ = std::make_unique<control::ControlServer>(control, board_, commands_, handler_.get());
    if (auto st = server_->Start(); !st.ok()) {
      spdlog::warn("control socket unavailable ({}); the queue runs without it", st.error().message);
      server_.reset();
    }
    Idle(true);
    if (ctx_.notifier)
      if (auto st = ctx_.notifier->NotifyReady(idle_text_); !st.ok())
        spdlog::warn("systemd notify: {}", st.error().message);
    bool startup = true;
    while (!StopRequested()) {
      auto next = TakeNext(startup);
      startup = false;
      if (!next.ok()) {
        spdlog::error("queue: {}", next.error().message);
        fatal_ = true;
        break;
      }
      if (!next.value()) {
        if (ctx_.once) break;
        Idle(false);
        queue_.WaitForChange(kIdleWake);
        continue;
      }
      RunItem(*next.value());
      if (interrupted_) break;
    }
    if (server_) server_->Stop();
    Idle(false);
    if (ctx_.notifier) (void)ctx_.notifier->NotifyStopping("stopping; " + idle_text_);  // no systemd listening is fine
    if (fatal_ || interrupted_) return run::kExitFailed;
    return ctx_.once ? exit_code_ : run::kExitOk;
  }

 private:
  bool StopRequested() const { return ctx_.stop_requested && ctx_.stop_requested->load(); }

  // The backwards-compatible start: `standcal daemon --config FILE` with
  // nothing queued calibrates FILE, as the daemon did before the queue.
  void SubmitOwnRunIfEmpty() {
    if (!daemon_config_.queue.run_at_start) return;
    std::error_code ec;
    const std::string file = fs::absolute(daemon_config_.file, ec).lexically_normal().string();
    auto submitted = queue_.With([&](store::RunQueue& q) -> Result<bool> {
      auto running = q.Running();
      if (!running) return running.error();
      auto pending = q.PendingCount();
      if (!pending) return pending.error();
      if (*running || *pending > 0) return false;
      auto ids = q.Submit(file, 1);
      if (!ids) return ids.error();
      return true;
    });
    if (!submitted.ok())
      spdlog::error("queue: cannot submit {}: {}", file, submitted.error().message);
    else if (submitted.value())
      spdlog::info("queue: empty at start; submitted {} (queue.run_at_start)", file);
  }

  // The item to run now, marked running; nullopt when there is none (or the
  // queue is paused). An item already running (its process died) is
  // continued at start-up, and later only while the queue is not paused.
  // Under the queue's lock, with the run's command queue emptied: a command
  // or abort meant for the previous run must not reach this one.
  Result<std::optional<store::QueueItem>> TakeNext(bool startup) {
    return queue_.With([&](store::RunQueue& q) -> Result<std::optional<store::QueueItem>> {
      while (commands_.TryPop()) {
      }
      commands_.ClearAbort();
      auto flags = q.Flags();
      if (!flags) return flags.error();
      auto running = q.Running();
      if (!running) return running.error();
      if (*running) {
        if (startup || !flags->paused) return running;
        return std::optional<store::QueueItem>();
      }
      if (flags->paused) return std::optional<store::QueueItem>();
      auto next = q.NextPending();
      if (!next || !*next) return next;
      if (Status s = q.Start((*next)->id); !s) return s.error();
      return q.Get((*next)->id);
    });
  }

  void Finish(const store::QueueItem& item, store::QueueItemState end, const std::string& reason) {
    if (auto st = queue_.With([&](store::RunQueue& q) { return q.Finish(item.id, end, reason); }); !st.ok())
      spdlog::error("queue: cannot record the end of item {}: {}", item.id, st.error().message);
    spdlog::info("queue: item {} {}{}", item.id, ToString(end), reason.empty() ? "" : ": " + reason);
  }

  void PauseQueue(const std::string& reason) {
    if (auto st = queue_.With([&](store::RunQueue& q) { return q.SetPaused(true, reason); }); !st.ok())
      spdlog::error("queue: cannot pause: {}", st.error().message);
    spdlog::warn("queue paused: {}", reason);
  }

  // A running item whose run had already ended before the daemon stopped
  // (killed between the run's end and the queue's record of it) is recorded
  // as it ended, not run again. True when that was the case.
  bool RecordEndedRun(const store::QueueItem& item) {
    if (item.run_id.empty()) return false;
    auto store =
        store::RunStore::Open((fs::path(ctx_.data_dir) / item.run_id).string(), store::RunStore::Mode::kReadOnly);
    if (!store.ok()) return false;  // the run will say what is wrong with it
    auto meta = store->Metadata();
    if (!meta.ok() || store::IsUnfinished(meta->state)) return false;
    const store::QueueItemState end = meta->state == store::RunState::kCompleted ? store::QueueItemState::kCompleted
                                      : meta->state == store::RunState::kAborted ? store::QueueItemState::kAborted
                                                                                 : store::QueueItemState::kFailed;
    Finish(item, end, meta->failure_reason);
    return true;
  }

  void RunItem(const store::QueueItem& item) {
    settings::DaemonConfig config;
    try {
      config = settings::LoadDaemonConfig(item.config_path);
    } catch (const config::ConfigError& e) {
      // Changed or removed since it was submitted.
      const std::string why = std::string("configuration error: ") + e.what();
      if (!item.run_id.empty() && !RecordEndedRun(item)) {
        // Its run holds measurements and stays unfinished: failing the item
        // would hand that run to the next item (a run resumes the data
        // directory's unfinished run). Wait for the operator instead.
        exit_code_ = run::kExitFailed;
        PauseQueue("item " + std::to_string(item.id) + ": " + why + "; its run " + item.run_id +
                   " stays unfinished: fix the file, then `standcal queue resume` continues it");
        return;
      }
      Finish(item, store::QueueItemState::kFailed, why);
      exit_code_ = run::kExitFailed;
      if (daemon_config_.queue.stop_on_failure) PauseQueue("item " + std::to_string(item.id) + " failed: " + why);
      return;
    }
    if (RecordEndedRun(item)) return;
    auto pending = queue_.With([](store::RunQueue& q) { return q.PendingCount(); });
    const std::string context = "(queue: item " + std::to_string(item.id) + ", " + RepeatText(item) + ", " +
                                std::to_string(pending.ok() ? pending.value() : 0) + " pending)";
    spdlog::info("queue: item {} started: {} {}", item.id, item.config_path, context);
    if (ctx_.notifier) ctx_.notifier->SetStatusContext(context);
    control::StatusSnapshot fresh;
    fresh.phase = control::RunPhase::kStarting;
    board_.Set(fresh);

    run::RunContext rc;
    rc.data_dir = ctx_.data_dir;
    rc.foreground = false;
    rc.stop_requested = ctx_.stop_requested;
    rc.notifier = ctx_.notifier;
    rc.make_hardware = ctx_.make_hardware ? ctx_.make_hardware : run::HardwareMaker(hardware::MakeHardware);
    rc.commands = &commands_;
    rc.status = &board_;
    rc.control_socket = false;  // the daemon's server serves the whole queue
    std::string recorded = item.run_id;
    auto record = [&](const std::string& run_id) {
      if (!recorded.empty() || run_id.empty()) return;
      recorded = run_id;
      if (auto st = queue_.With([&](store::RunQueue& q) { return q.SetRunId(item.id, run_id); }); !st.ok())
        spdlog::error("queue: cannot record the run id of item {}: {}", item.id, st.error().message);
    };
    // The run's id is on the board once its store is open, before the first
    // step that touches the devices.
    rc.on_step = [&](run::RunStep step, int position) {
      record(board_.Get().run_id);
      if (ctx_.on_step) ctx_.on_step(step, position);
    };
    const run::RunSummary summary = run::ExecuteRun(config, rc);
    record(summary.run_id);
    if (!item.run_id.empty() && !summary.run_id.empty() && summary.run_id != item.run_id)
      spdlog::warn("queue: item {} was run {} but continued run {} (the data directory's newest unfinished run)",
                   item.id, item.run_id, summary.run_id);
    if (ctx_.notifier) ctx_.notifier->SetStatusContext("");
    spdlog::info("{}", summary.BriefReport());
    exit_code_ = summary.completed ? run::kExitOk : run::kExitFailed;
    if (summary.resumable) {
      if (StopRequested()) {
        interrupted_ = true;  // the item stays running: the next start continues it
        return;
      }
      PauseQueue("item " + std::to_string(item.id) + ": " + summary.message +
                 " (the item stays running: `standcal queue resume` continues it)");
      return;
    }
    const store::QueueItemState end = EndStateOf(summary);
    Finish(item, end, end == store::QueueItemState::kCompleted ? "" : summary.message);
    if (end == store::QueueItemState::kFailed && (daemon_config_.queue.stop_on_failure || config.queue.stop_on_failure))
      PauseQueue("item " + std::to_string(item.id) + " failed (queue.stop_on_failure): " + summary.message);
  }

  // The board and STATUS= while nothing runs: "idle, 2 pending".
  void Idle(bool force) {
    auto state = queue_.With([](store::RunQueue& q) -> Result<std::pair<int, store::QueueFlags>> {
      auto pending = q.PendingCount();
      if (!pending) return pending.error();
      auto flags = q.Flags();
      if (!flags) return flags.error();
      return std::make_pair(pending.value(), flags.value());
    });
    std::string text = "idle";
    if (state.ok()) {
      text += ", " + std::to_string(state->first) + " pending";
      if (state->second.paused) text += "; queue paused: " + state->second.pause_reason;
    }
    board_.Update([&](control::StatusSnapshot& s) {
      if (s.phase == control::RunPhase::kIdle && text == idle_text_) return;
      control::StatusSnapshot idle;
      idle.phase = control::RunPhase::kIdle;
      idle.last_report_dir = s.last_report_dir;
      idle.last_error = state.ok() ? "" : state.error().message;
      idle.updated_utc = store::UtcNowIso8601();
      s = idle;
    });
    if (ctx_.notifier) {
      if (force || text != idle_text_)
        if (auto st = ctx_.notifier->SetStatus(text); !st.ok()) spdlog::warn("systemd status: {}", st.error().message);
      if (auto st = ctx_.notifier->KickWatchdogIfDue(); !st.ok())
        spdlog::warn("systemd watchdog: {}", st.error().message);
    }
    idle_text_ = text;
  }

  const settings::DaemonConfig& daemon_config_;
  const QueueDaemonContext& ctx_;
  LockedRunQueue queue_;
  control::StatusBoard board_;
  control::CommandQueue commands_;
  std::unique_ptr<QueueRequestHandler> handler_;
  std::unique_ptr<control::ControlServer> server_;
  std::string idle_text_;
  int exit_code_ = run::kExitOk;
  bool fatal_ = false;  // the queue file failed
  bool interrupted_ = false;
};

}  // namespace

int RunQueueDaemon(const settings::DaemonConfig& daemon_config, const QueueDaemonContext& context) {
  try {
    auto queue = store::RunQueue::Open(context.data_dir);
    if (!queue.ok()) {
      spdlog::error("queue: {}", queue.error().message);
      return run::kExitFailed;
    }
    QueueLoop loop(daemon_config, context, std::move(queue).value());
    return loop.Run();
  } catch (const std::exception& e) {
    spdlog::error("queue: internal error: {}", e.what());
  } catch (...) {
    spdlog::error("queue: internal error (unknown exception)");
  }
  return run::kExitFailed;
}

}  // namespace standcal::service
