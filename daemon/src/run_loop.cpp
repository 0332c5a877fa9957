// The run loop (issue 4): plan → for each position move, settle, acquire,
// check, store → estimates → report. It never throws: every failure is a value
// that ends in a safe state (axes stopped, run marked with a reason people
// understand, everything measured so far kept in the store).
#include <spdlog/spdlog.h>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <thread>

#include "standcal/daemon/bench_time.hpp"
#include "standcal/daemon/plausibility_check.hpp"
#include "standcal/daemon/run.hpp"
#include "standcal/daemon/run_plan_source.hpp"
#include "standcal/daemon/sim_process.hpp"
#include "standcal/drivers/register_map.hpp"
#include "standcal/version.hpp"

namespace standcal::daemon {

namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

double SecondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

bool WriteTextFile(const fs::path& path, const std::string& text, std::string& error) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) {
      error = "cannot write " + tmp.string() + " (disk full or read-only?)";
      return false;
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    error = "cannot rename " + tmp.string() + ": " + ec.message();
    return false;
  }
  return true;
}

class RunLoop {
 public:
  RunLoop(const DaemonConfig& config, const RunContext& context) : config_(config), ctx_(context) {}

  RunSummary Execute() {
    const auto t0 = Clock::now();
    try {
      return ExecuteSteps(t0);
    } catch (const std::exception& e) {
      // Nothing below should throw; if something does (a library), stop safely.
      SafeStop(std::string("internal error: ") + e.what() + "; everything stored so far is kept", RunState::kFailed);
    } catch (...) {
      SafeStop("internal error (unknown exception); everything stored so far is kept", RunState::kFailed);
    }
    try {
      return Finish(t0);
    } catch (...) {
      return summary_;
    }
  }

  RunSummary ExecuteSteps(Clock::time_point t0) {
    summary_.state = RunState::kFailed;
    if (!OpenOrCreateRun()) return Finish(t0);
    AnnouncePlan();
    StartControl();
    if (!StartHardware()) {
      SafeStop("hardware: " + summary_.message, RunState::kFailed);
      return Finish(t0);
    }
    MeasureAllPositions();
    if (!stopped_) Conclude();
    return Finish(t0);
  }

 private:
  // ---- run set-up and resume -------------------------------------------
  // The data directory must take new files (a read-only mount would otherwise
  // surface as an obscure SQLite error about the store).
  bool DataDirWritable() {
    const fs::path probe = fs::path(ctx_.data_dir) / (".standcal-write-test-" + std::to_string(::getpid()));
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd < 0) {
      const int err = errno;
      summary_.message = "the data directory " + ctx_.data_dir + " is not writable (" + std::strerror(err) +
                         (err == EROFS ? ": a read-only file system" : err == ENOSPC ? ": the disk is full" : "") +
                         "); nothing was changed — make it writable and start again to continue";
      return false;
    }
    ::close(fd);
    ::unlink(probe.c_str());
    return true;
  }

  bool OpenOrCreateRun() {
    if (!DataDirWritable()) return false;
    auto unfinished = FindUnfinishedRun(ctx_.data_dir);
    if (!unfinished.ok()) {
      summary_.message = unfinished.error().message;
      return false;
    }
    if (unfinished.value()) {
      auto opened = RunStore::Open(*unfinished.value());
      if (!opened.ok()) {
        summary_.message = opened.error().message;
        return false;
      }
      store_ = std::make_unique<RunStore>(std::move(opened).value());
      try {
        const auto file = config::Section::LoadFile((fs::path(store_->run_dir()) / "plan.yaml").string());
        plan_ = estimator::PlanFromYaml(file, config_.plan);
      } catch (const config::ConfigError& e) {
        summary_.message = std::string("cannot resume: the run's plan is unreadable: ") + e.what();
        return false;
      } catch (const std::exception& e) {
        summary_.message = "cannot resume: the run's plan " + (fs::path(store_->run_dir()) / "plan.yaml").string() +
                           " is unreadable: " + e.what();
        return false;
      }
      Log(EventLevel::kInfo, "resuming run " + RunIdOf() + " in " + store_->run_dir());
      if (auto s = store_->MarkState(RunState::kRunning); !s.ok()) Warn("cannot mark the run running: " + s.error().message);
    } else {
      if (!config_.run.plan_file.empty()) {
        try {
          plan_ = estimator::PlanFromYaml(config::Section::LoadFile(config_.run.plan_file), config_.plan);
        } catch (const config::ConfigError& e) {
          summary_.message = e.what();
          return false;
        }
      } else {
        Print("Computing the optimal plan (%s, grid step %g°/%g°)...\n", estimator::ToString(config_.plan.convention),
              config_.plan.grid.alpha.step_deg, config_.plan.grid.beta.step_deg);
        plan_ = ComputeRunPlan(config_, ctx_.data_dir, plan_provenance_);
        if (!plan_.summary.ok) {
          summary_.message = "plan: " + plan_.summary.message;
          return false;
        }
        Print("%s\n", plan_.summary.BriefReport().c_str());
      }
      OrderForRun(plan_, config_);
      std::vector<PlannedPosition> planned;
      for (size_t i = 0; i < plan_.positions.size(); ++i)
        planned.push_back({int(i), plan_.positions[i].alpha_deg, plan_.positions[i].beta_deg});
      RunStoreOptions store_options = config_.store;
      store_options.data_dir = ctx_.data_dir;
      NewRun run;
      run.config_text = config_.text;
      run.software_version = kVersion;
      run.block_serial = config_.run.block_serial;
      run.stand = config_.hardware.backend == "simulated" ? "standsim (simulated)" : config_.run.stand;
      run.run_id = MakeRunId();
      const fs::path new_dir = fs::path(ctx_.data_dir) / run.run_id;
      const bool existed = fs::exists(new_dir);
      auto created = RunStore::Create(store_options, run, planned);
      if (!created.ok()) {
        summary_.message = created.error().message;
        // A store half-written on a full disk would block every later start
        // ("cannot inspect run"): remove what this attempt created (it holds
        // no measurement).
        std::error_code ec;
        if (!existed && fs::exists(new_dir, ec)) {
          fs::remove_all(new_dir, ec);
          summary_.message += ec ? "; the partial run directory " + new_dir.string() + " could not be removed: " + ec.message()
                                 : "; the partial run directory was removed";
        }
        return false;
      }
      store_ = std::make_unique<RunStore>(std::move(created).value());
      std::string error;
      if (!WriteTextFile(fs::path(store_->run_dir()) / "plan.yaml", estimator::PlanToYaml(plan_), error)) {
        // Without its plan the run can never be resumed, and it holds no
        // measurement yet: remove it rather than leave a run that blocks every
        // later start (its failure could not be recorded on a full disk either).
        store_.reset();
        std::error_code ec;
        fs::remove_all(new_dir, ec);
        summary_.message = error + (ec ? "; the new run directory " + new_dir.string() + " could not be removed: " + ec.message()
                                       : "; the new run directory was removed");
        return false;
      }
      Log(EventLevel::kInfo, "new run " + RunIdOf() + " with " + std::to_string(planned.size()) + " positions");
    }
    summary_.run_id = RunIdOf();
    summary_.run_dir = store_->run_dir();
    auto planned = store_->Plan();
    if (!planned.ok()) {
      summary_.message = planned.error().message;
      return false;
    }
    planned_ = planned.value();
    summary_.positions_total = int(planned_.size());
    auto done = store_->CompletedPositions();
    summary_.positions_resumed = done.ok() ? int(done.value().size()) : 0;
    board_.Update([&](StatusSnapshot& s) {
      s.run_id = summary_.run_id;
      s.positions_total = summary_.positions_total;
      s.positions_done = summary_.positions_resumed;
      s.phase = RunPhase::kConnecting;
    });
    return true;
  }

  // The plan and its predicted bench time with the breakdown, before the
  // first move (bench_time.hpp); kept in the run's events too.
  void AnnouncePlan() {
    for (const std::string& line : PlanAndBenchTimeLines(plan_, plan_provenance_)) {
      Print("%s\n", line.c_str());
      Log(EventLevel::kInfo, line);
    }
  }

  std::string RunIdOf() const {
    auto m = store_->Metadata();
    return m.ok() ? m.value().run_id : fs::path(store_->run_dir()).filename().string();
  }

  void StartControl() {
    ControlSocketOptions options = config_.control;
    if (!config_.control_configured && ctx_.foreground) {
      // A foreground run talks to its own user: socket beside the data, no group.
      options.socket_path = (fs::path(ctx_.data_dir) / "control.sock").string();
      options.group.clear();
    }
    server_ = std::make_unique<ControlServer>(options, board_, commands_);
    if (auto s = server_->Start(); !s.ok()) {
      Warn("control socket unavailable (" + s.error().message + "); the run continues without it");
      server_.reset();
    }
  }

  bool StartHardware() {
    drivers::TurntableOptions tt = config_.turntable;
    drivers::BlockOptions bl = config_.block;
    if (config_.hardware.backend == "simulated") {
      time_scale_ = config_.hardware.simulator.time_scale;
      const fs::path dir = store_->run_dir();
      std::string error;
      if (!WriteTextFile(dir / "simulator.yaml", config_.hardware.simulator_yaml, error)) {
        summary_.message = error;
        return false;
      }
      const std::string path = config_.hardware.standsim_path.empty() ? DefaultStandsimPath() : config_.hardware.standsim_path;
      sim_ = std::make_unique<SimulatorProcess>();
      if (auto s = sim_->Start(path, (dir / "simulator.yaml").string(), (dir / "truth.yaml").string()); !s.ok()) {
        summary_.message = s.error().message;
        return false;
      }
      const auto& e = sim_->endpoints();
      if (e.modbus_kind == "modbus-tcp") {
        tt.transport = drivers::ModbusTransport::kTcp;
        tt.tcp.host = e.host;
        tt.tcp.port = e.port;
      } else {
        tt.transport = drivers::ModbusTransport::kRtu;
        tt.rtu.device = e.rtu_device;
        tt.rtu.rs485 = false;  // a pty cannot do RS-485 mode
      }
      bl.serial.device = e.block_device;
      bl.transport = drivers::TransportKind::kTermios;
      Log(EventLevel::kInfo, "simulator pid " + std::to_string(sim_->pid()) + ": " + e.modbus_kind + " " +
                                 (e.rtu_device.empty() ? e.host + ":" + std::to_string(e.port) : e.rtu_device) +
                                 ", block " + e.block_device + ", time scale " + std::to_string(time_scale_));
    }
    turntable_ = std::make_unique<drivers::ModbusTurntable>(tt);
    turntable_->SetAbortCheck([this] { return AbortWanted(); });
    block_ = std::make_unique<drivers::SerialBlock>(bl);
    if (auto s = turntable_->Connect(); !s.ok()) {
      summary_.message = s.error().message;
      return false;
    }
    if (auto s = turntable_->Enable(); !s.ok()) {
      summary_.message = s.error().message;
      return false;
    }
    if (auto s = block_->Open(); !s.ok()) {
      summary_.message = s.error().message;
      return false;
    }
    Log(EventLevel::kInfo, "connected: " + turntable_->Describe() + "; " + block_->Describe());
    if (ctx_.notifier) ctx_.notifier->NotifyReady("run " + summary_.run_id + ": connected");
    return true;
  }

  // ---- the positions ------------------------------------------------------
  // Every planned position, up to run.max_attempts attempts each; with
  // run.remeasure_failed_at_end the positions that failed get a second round
  // of max_attempts at the end (a transient — creep, a thermal trend — has
  // usually passed by then).
  void MeasureAllPositions() {
    bench_ = BenchTimer::Resume(store_->run_dir(), time_scale_);
    const auto loop_start = Clock::now();
    int measured_here = 0;
    const int rounds = config_.run.remeasure_failed_at_end ? 2 : 1;
    for (int round = 0; round < rounds; ++round) {
      const bool last_round = round + 1 == rounds;
      const int attempt_limit = config_.run.max_attempts * (round + 1);
      bool any_left = false;
      consecutive_failed_ = 0;
      for (size_t i = 0; i < planned_.size(); ++i) {
        const PlannedPosition& p = planned_[i];
        auto attempts = store_->AttemptCount(p.index);
        auto completed = store_->CompletedPositions();
        if (!attempts.ok() || !completed.ok()) {
          SafeStop("store unreadable: " + (!attempts.ok() ? attempts.error().message : completed.error().message), RunState::kFailed);
          return;
        }
        const bool done = std::any_of(completed.value().begin(), completed.value().end(),
                                      [&](const MeasuredPosition& m) { return m.index == p.index; });
        if (done) continue;
        int attempt = attempts.value();
        if (round > 0 && attempt < attempt_limit) {
          Log(EventLevel::kInfo, "position " + std::to_string(p.index + 1) + ": measured again at the end of the run");
        }
        const Attempts result = AttemptUntilPassed(p, int(i) + 1, attempt, attempt_limit);
        if (result == Attempts::kStop) return;
        const bool passed = result == Attempts::kPassed;
        if (passed) {
          if (attempt > 1) ++summary_.remeasured;
          ++summary_.positions_measured_now;
          ++measured_here;
          consecutive_failed_ = 0;
        } else {
          ++consecutive_failed_;
          if (last_round) {
            if (attempt > 1) ++summary_.remeasured;
            ++summary_.failed_positions;
            Log(EventLevel::kError, "position " + std::to_string(p.index + 1) + " failed its checks " +
                                        std::to_string(attempt) + " times; it is reported, not used");
          } else {
            any_left = true;
            Log(EventLevel::kWarning, "position " + std::to_string(p.index + 1) + " failed its checks " +
                                          std::to_string(attempt) + " times; it is measured again at the end");
          }
          if (config_.run.max_consecutive_failed > 0 && consecutive_failed_ >= config_.run.max_consecutive_failed) {
            SafeStop(std::to_string(consecutive_failed_) + " positions in a row failed their checks " +
                         std::to_string(config_.run.max_attempts) + " times each (last: " + LastFailureOf(p.index) +
                         "); the stand or block is not fit to measure, so the run stops instead of using bench "
                         "time (run.max_consecutive_failed)",
                     RunState::kFailed);
            BuildReport(config_, *store_, plan_);
            return;
          }
        }
        const double per_position = SecondsSince(loop_start) / std::max(measured_here, 1);
        board_.Update([&](StatusSnapshot& s) {
          s.positions_done += passed ? 1 : 0;
          s.eta_s = per_position * double(planned_.size() - i - 1);
        });
      }
      if (!any_left) break;
    }
  }

  std::string LastFailureOf(int index) {
    auto measured = store_->MeasuredPositions();
    if (!measured.ok()) return "unknown";
    for (auto it = measured->rbegin(); it != measured->rend(); ++it)
      if (it->index == index && !it->failures.empty()) return it->failures.front();
    return "unknown";
  }

  enum class Outcome { kPassed, kFailedCheck, kFatal };
  enum class Attempts { kPassed, kFailed, kStop };

  // Measures `p` (shown as position `shown` of the plan) until an attempt
  // passes or `attempt` reaches `limit`; `attempt` is the number of the last
  // one. kStop: the run must end now (a command, a signal, a fatal error).
  Attempts AttemptUntilPassed(const PlannedPosition& p, int shown, int& attempt, int limit) {
    while (attempt < limit) {
      ++attempt;
      if (!HandleCommands()) return Attempts::kStop;
      board_.Update([&](StatusSnapshot& s) {
        s.position = shown;
        s.attempt = attempt;
        s.planned_alpha_deg = p.alpha_deg;
        s.planned_beta_deg = p.beta_deg;
      });
      const auto attempt_start = Clock::now();
      const Outcome outcome = MeasureOnce(p, attempt);
      if (auto s = bench_.EndAttempt(Clock::now() - attempt_start); !s.ok()) Warn(s.error().message);
      if (stopped_ || outcome == Outcome::kFatal) return Attempts::kStop;
      if (outcome == Outcome::kPassed) return Attempts::kPassed;
    }
    return Attempts::kFailed;
  }

  Outcome MeasureOnce(const PlannedPosition& p, int attempt) {
    const std::string started = UtcNowIso8601();
    char where[96];
    std::snprintf(where, sizeof where, "position %d/%zu (alpha %.4f°, beta %.4f°) attempt %d", p.index + 1,
                  planned_.size(), p.alpha_deg, p.beta_deg, attempt);
    SetPhase(RunPhase::kMoving, where);
    auto phase_start = Clock::now();
    auto move = MoveWithRecovery({p.alpha_deg, p.beta_deg});
    bench_.Add(BenchPhase::kMove, Clock::now() - phase_start);
    if (!move.ok() && move.error().code == Error::Code::kMissedTarget && !stopped_) {
      // The stand did not hold the target (a stall, creep): this attempt
      // fails, the position is measured again (and a persistent problem stops
      // the run through run.max_consecutive_failed).
      turntable_->Stop();
      Log(EventLevel::kWarning, std::string(where) + ": " + move.error().message);
      return StoreFailedAttempt(p, attempt, started, move.error().message);
    }
    if (!move.ok()) {
      if (stopped_) return Outcome::kFatal;
      SafeStop(std::string(where) + ": " + move.error().message, RunState::kFailed);
      return Outcome::kFatal;
    }
    SetPhase(RunPhase::kSettling, where);
    phase_start = Clock::now();
    auto settled = Settle({p.alpha_deg, p.beta_deg});
    bench_.Add(BenchPhase::kSettle, Clock::now() - phase_start);
    if (!settled.ok()) {
      if (stopped_) return Outcome::kFatal;
      Log(EventLevel::kWarning, std::string(where) + ": " + settled.error().message);
      return StoreFailedAttempt(p, attempt, started, settled.error().message);
    }
    phase_start = Clock::now();
    auto block_settled = SettleBlock();
    bench_.Add(BenchPhase::kBlockSettle, Clock::now() - phase_start);
    if (!block_settled.ok()) {
      if (stopped_) return Outcome::kFatal;
      Log(EventLevel::kWarning, std::string(where) + ": " + block_settled.error().message);
      return StoreFailedAttempt(p, attempt, started, block_settled.error().message);
    }
    SetPhase(RunPhase::kMeasuring, where);
    PositionSeries series;
    phase_start = Clock::now();
    auto acquired = Acquire(series, config_.run.dwell_s, true);
    bench_.Add(BenchPhase::kDwell, Clock::now() - phase_start);
    if (!acquired.ok()) {
      if (stopped_) return Outcome::kFatal;
      Log(EventLevel::kWarning, std::string(where) + ": " + acquired.error().message);
      return StoreFailedAttempt(p, attempt, started, acquired.error().message);
    }
    auto checked = CheckPosition(series, config_.checks);
    if (!checked.ok()) return StoreFailedAttempt(p, attempt, started, checked.error().message);
    PositionCheckResult& check = checked.value();
    // Plausibility before anything is used (frozen, saturated, impossible values).
    for (std::string& f : CheckPlausibility(series, check, MakePlausibilityLimits(config_.plan, config_.run.g_model, config_.checks))) {
      check.passed = false;
      check.failures.push_back(std::move(f));
    }
    if (const std::string gap = AngleCoverageOf(series, check); !gap.empty()) {
      check.passed = false;
      check.failures.push_back("encoders: " + gap +
                               " — the host fell behind the block stream, so the angle checks cannot vouch for "
                               "the stand while the samples were taken");
    }
    board_.Update([&](StatusSnapshot& s) {
      s.alpha_spread_deg = check.alpha.spread;
      s.beta_spread_deg = check.beta.spread;
      s.alpha_trend_deg_s = check.alpha.slope;
      s.beta_trend_deg_s = check.beta.slope;
      for (int k = 0; k < 3; ++k) {
        s.accel_spread[k] = check.accel[k].cut.kept.spread;
        s.accel_trend_per_s[k] = check.accel[k].cut.kept.slope;
      }
      s.dwell_samples = int64_t(series.accel_t_s.size());
    });
    const drivers::AnglePair reached{check.alpha.mean, check.beta.mean};
    MeasuredPosition record = MakeMeasuredPosition(p, attempt, reached, check, started, UtcNowIso8601());
    if (auto s = store_->StorePosition(record, config_.store.store_raw_samples ? &series : nullptr); !s.ok()) {
      SafeStop("cannot store " + std::string(where) + ": " + s.error().message +
                   " — the positions stored before are intact; free space or fix permissions and restart to resume",
               RunState::kFailed);
      return Outcome::kFatal;
    }
    std::string line = std::string(where) + (check.passed ? ": passed" : ": FAILED");
    for (const auto& f : check.failures) line += "; " + f;
    Log(check.passed ? EventLevel::kInfo : EventLevel::kWarning, line);
    Print("[%3d/%zu] alpha %8.3f beta %8.3f  attempt %d  %s\n", p.index + 1, planned_.size(), p.alpha_deg,
          p.beta_deg, attempt, check.passed ? "ok" : ("re-measure: " + (check.failures.empty() ? "" : check.failures[0])).c_str());
    return check.passed ? Outcome::kPassed : Outcome::kFailedCheck;
  }

  // The encoder readings must cover the samples the calibration uses (the
  // earliest sample any accelerometer keeps after its transient cut, to the
  // last sample), with no gap longer than 3 read intervals, a quarter of the dwell, or
  // 50 ms of wall time (host scheduling jitter, × the simulator's time
  // scale), whichever is longest. On a real stand (time scale 1) that is a
  // quarter of the dwell or 3 reads: far tighter than the host stall that
  // hides a creep. A simulator running 200× faster turns 50 ms of jitter into
  // 10 stand seconds, more than a test's dwell: sub-dwell timing of encoder
  // reads cannot be verified there, and only the consistency check after
  // estimation catches what a late read missed.
  std::string AngleCoverageOf(const PositionSeries& series, const PositionCheckResult& check) const {
    if (series.accel_t_s.empty()) return "";
    double start = series.accel_t_s.back();
    for (const auto& a : check.accel)
      if (a.cut.first_kept < series.accel_t_s.size()) start = std::min(start, series.accel_t_s[a.cut.first_kept]);
    constexpr double kHostJitterWallS = 0.05;
    const double max_gap = std::max({3 * config_.run.angle_read_interval_s, 0.25 * config_.run.dwell_s,
                                     kHostJitterWallS * time_scale_});
    return AngleCoverageProblem(series.angle_t_s, start, series.accel_t_s.back(), max_gap);
  }

  Outcome StoreFailedAttempt(const PlannedPosition& p, int attempt, const std::string& started, const std::string& why) {
    PositionCheckResult none;
    none.passed = false;
    none.failures = {why};
    MeasuredPosition record = MakeMeasuredPosition(p, attempt, {std::nan(""), std::nan("")}, none, started, UtcNowIso8601());
    if (auto s = store_->StorePosition(record); !s.ok()) {
      SafeStop("cannot store a failed attempt: " + s.error().message, RunState::kFailed);
      return Outcome::kFatal;
    }
    Print("[%3d/%zu] alpha %8.3f beta %8.3f  attempt %d  re-measure: %s\n", p.index + 1, planned_.size(), p.alpha_deg,
          p.beta_deg, attempt, why.c_str());
    return Outcome::kFailedCheck;
  }

  static bool LinkError(Error::Code c) {
    return c == Error::Code::kTimeout || c == Error::Code::kIo || c == Error::Code::kProtocol ||
           c == Error::Code::kNotConnected;
  }

  // Waits `seconds` of wall time unless an abort or signal arrives; false then.
  bool Backoff(double seconds) {
    const auto until = Clock::now() + std::chrono::duration<double>(seconds);
    while (Clock::now() < until) {
      if (AbortWanted()) return false;
      Tick();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
  }

  // A move that failed: a drive fault is reset and the move re-commanded (at
  // most twice); a link problem (timeouts, bad CRCs, exception replies, a lost
  // connection) is retried with back-off for up to run.io_recovery_s; an
  // e-stop or a missed target ends the move.
  Result<drivers::MoveReport> MoveWithRecovery(drivers::AnglePair target) {
    const auto t0 = Clock::now();
    int fault_resets = 0;
    double delay = 0.2;
    for (;;) {
      auto move = turntable_->MoveTo(target);
      if (move.ok()) return move;
      if (AbortWanted()) {
        StopForRequest();
        return move;
      }
      const auto code = move.error().code;
      if (code == Error::Code::kDeviceFault && EstopActive()) {
        // Someone pressed the emergency stop: software never releases it.
        return MakeError(Error::Code::kDeviceFault,
                         "emergency stop is active (" + move.error().message +
                             "); the run is stopped. Release the e-stop, check the stand, then start a new run; "
                             "every position measured so far is kept in the store");
      }
      if (code == Error::Code::kMissedTarget) return move;  // the driver already retried RTRY times: a real miss
      if (code == Error::Code::kDeviceFault) {
        if (++fault_resets > 2) return move;
        Log(EventLevel::kWarning, "move failed (" + move.error().message + "); resetting the fault");
        if (auto s = turntable_->ResetFault(); !s.ok()) {
          if (!LinkError(s.error().code)) return s.error();
          continue;  // the link again: retried below on the next round
        }
        if (auto s = turntable_->Enable(); !s.ok() && !LinkError(s.error().code)) return s.error();
        continue;
      }
      if (!LinkError(code) || SecondsSince(t0) + delay > config_.run.io_recovery_s) return move;
      Log(EventLevel::kWarning, "move failed (" + move.error().message + "); retrying in " +
                                    std::to_string(int(delay * 1000)) + " ms");
      if (!Backoff(delay)) {
        StopForRequest();
        return move;
      }
      delay = std::min(delay * 2, 3.0);
      // The driver reconnects on the next request. A fault that appeared
      // meanwhile (the link was down) shows in the next MoveTo's first poll.
    }
  }

  // The stop command, insisted on: a lost request is retried with back-off
  // (bounded, about 3 s) on a fresh connection if need be.
  Status StopAxes() {
    Status last = OkStatus();
    double delay = 0.1;
    const auto t0 = Clock::now();
    for (int i = 0; i < 6 && (i == 0 || SecondsSince(t0) < 8); ++i) {  // each try may reconnect (seconds)
      last = turntable_->Stop();
      if (last.ok()) return last;
      std::this_thread::sleep_for(std::chrono::duration<double>(delay));
      delay *= 2;
      Tick();
    }
    return last;
  }

  // The e-stop bit as the controller reports it now (false if unreadable).
  bool EstopActive() {
    auto st = turntable_->ReadStatus();
    return st.ok() && st->estop;
  }

  Status Settle(drivers::AnglePair target) {
    const double settle_wall = config_.run.settle_time_s / time_scale_;
    const double timeout_wall = config_.run.settle_timeout_s / time_scale_ + 2.0;
    const auto t0 = Clock::now();
    bool inside = false;
    Clock::time_point inside_since{};
    const auto poll = std::chrono::duration<double>(std::min(0.05, std::max(settle_wall / 20, 0.001)));
    while (true) {
      if (AbortWanted()) {
        StopForRequest();
        return MakeError(Error::Code::kCancelled, "stopped while settling");
      }
      auto reading = turntable_->ReadAngles();
      if (reading.ok()) {
        const double ea = drivers::AngleErrorDeg(reading->angles.alpha_deg, target.alpha_deg);
        const double eb = drivers::AngleErrorDeg(reading->angles.beta_deg, target.beta_deg);
        if (std::abs(ea) <= config_.turntable.deadband_deg && std::abs(eb) <= config_.turntable.deadband_deg) {
          if (!inside) {
            inside = true;
            inside_since = reading->time;
          }
          if (std::chrono::duration<double>(reading->time - inside_since).count() >= settle_wall) return OkStatus();
        } else {
          inside = false;
        }
      }
      if (SecondsSince(t0) > timeout_wall)
        return MakeError(Error::Code::kTimeout, "did not settle inside the deadband (" +
                                                    std::to_string(config_.turntable.deadband_deg) + "°) for " +
                                                    std::to_string(config_.run.settle_time_s) + " s within " +
                                                    std::to_string(config_.run.settle_timeout_s) + " s");
      Tick();
      std::this_thread::sleep_for(poll);
    }
  }

  // The block-settle phase (run.block_settle_*): first block_settle_min_s of
  // samples are read and dropped, then windows of block_settle_window_s are
  // read until two consecutive windows' means agree to within
  // block_settle_max_change_sigma·sigma·ĝ for every accelerometer. Time is
  // the block's (sample counts), so it does not depend on the host or on the
  // simulator's time scale. Why: the encoders settling says nothing about the
  // block; a warm-up re-triggered by the move can leave an offset of a few σ
  // in the dwell that no per-position check sees (finding 11).
  Status SettleBlock() {
    const RunOptions& r = config_.run;
    if (r.block_settle_min_s <= 0 && r.block_settle_window_s <= 0) return OkStatus();
    PositionSeries discard;
    if (r.block_settle_min_s > 0)
      if (auto s = Acquire(discard, r.block_settle_min_s, false); !s.ok()) return s;
    if (r.block_settle_window_s <= 0) return OkStatus();
    // sigma is required for a run (checked at start-up); without it there is no scale for "settled".
    const double limit = r.block_settle_max_change_sigma * config_.plan.sigma.value_or(0) * r.g_model;
    std::optional<std::array<double, kNumAccelerometers>> previous;
    double waited = r.block_settle_min_s;
    std::string last = "no window compared";
    while (true) {
      PositionSeries w;
      if (auto s = Acquire(w, r.block_settle_window_s, false); !s.ok()) return s;
      waited += r.block_settle_window_s;
      std::array<double, kNumAccelerometers> means{};
      for (int k = 0; k < kNumAccelerometers; ++k) {
        double sum = 0;
        for (double v : w.accel[k]) sum += v;
        means[k] = w.accel[k].empty() ? kNaN : sum / double(w.accel[k].size());
      }
      if (previous) {
        const BlockSettleStep step = CompareSettleWindows(*previous, means, limit);
        if (step.settled) return OkStatus();
        char buf[200];
        std::snprintf(buf, sizeof buf, "accelerometer %d window mean changed by %.3g > %.3g (%.2f sigma·g_model)",
                      step.worst + 1, step.change, limit, r.block_settle_max_change_sigma);
        last = buf;
      }
      previous = means;
      if (waited + r.block_settle_window_s > r.block_settle_timeout_s + 1e-9)
        return MakeError(Error::Code::kTimeout, "the block did not settle within run.block_settle_timeout_s (" +
                                                    std::to_string(r.block_settle_timeout_s) + " s): " + last);
    }
  }

  // Acquires `seconds` of block data: `seconds × rate` consecutive samples by
  // the block's counter, and (with_angles) the encoders every
  // `angle_read_interval_s` of *sample* time. The samples are timed by the
  // counter (stand time), so their statistics do not depend on how the host
  // scheduled this process, nor on the simulator's time scale.
  //
  // An encoder reading happens *now*, while the samples may have waited in
  // the serial buffers: when the host falls behind the stream, readings are
  // later than the samples they sit beside. So each reading is stamped with
  // the host time of the read, in stand time (× the simulator's time scale),
  // minus the smallest latency seen in this dwell (host arrival − counter
  // time of each sample): a reading taken while the freshest samples were
  // arriving gets its counter time, a late one a later time. The run loop then
  // checks that the readings cover the samples used (AngleCoverageProblem).
  Status Acquire(PositionSeries& series, double seconds, bool with_angles) {
    const double rate = config_.block.sample_rate_hz;
    const size_t need = size_t(std::ceil(seconds * rate));
    const size_t angle_every = std::max<size_t>(1, size_t(std::llround(config_.run.angle_read_interval_s * rate)));
    const double dwell_wall = seconds / time_scale_;
    // Without encoder reads the angle condition below is met from the start.
    auto angles_done = [&](size_t n) { return !with_angles || n * angle_every >= need; };
    std::vector<drivers::BlockSample> samples;
    std::vector<std::pair<double, drivers::AnglePair>> angles;  // (host time since t0, angles)
    // Smallest (host arrival × time scale − counter time) over the samples.
    double min_latency = std::numeric_limits<double>::infinity();
    block_->Flush();
    const auto t0 = Clock::now();
    auto last_sample = t0;
    int reopen_attempts = 0, angle_errors = 0;
    size_t next_angle_at = 0;
    while (samples.size() < need || !angles_done(angles.size())) {
      if (AbortWanted()) {
        StopForRequest();
        return MakeError(Error::Code::kCancelled, "stopped while measuring");
      }
      const size_t before = samples.size();
      if (samples.size() < need) {
        auto polled = block_->Poll(samples, std::chrono::milliseconds(5));
        if (!polled.ok()) {
          // The port failed (unplugged, hung up): reopen it with back-off for
          // up to run.io_recovery_s, then start the dwell again.
          Log(EventLevel::kWarning, "block stream error (" + polled.error().message + "); reopening");
          block_->Close();
          const auto lost_at = Clock::now();
          double delay = 0.05;
          Status reopened = MakeError(Error::Code::kIo, "not reopened");
          while (!(reopened = block_->Open()).ok()) {
            if (SecondsSince(lost_at) + delay > config_.run.io_recovery_s)
              return MakeError(Error::Code::kIo, "block stream lost: " + polled.error().message + "; reopening for " +
                                                     std::to_string(int(config_.run.io_recovery_s)) +
                                                     " s failed: " + reopened.error().message);
            if (!Backoff(delay)) {
              StopForRequest();
              return MakeError(Error::Code::kCancelled, "stopped while the block was disconnected");
            }
            delay = std::min(delay * 2, 2.0);
          }
          if (++reopen_attempts > 10)
            return MakeError(Error::Code::kIo, "block stream keeps failing after reopening: " + polled.error().message);
          Log(EventLevel::kInfo, "block reopened after " + std::to_string(SecondsSince(lost_at)) + " s");
          block_->Flush();
          samples.clear();  // a gap in the dwell: start it again
          angles.clear();
          min_latency = std::numeric_limits<double>::infinity();
          next_angle_at = 0;
          last_sample = Clock::now();
          continue;
        }
      }
      if (samples.size() > before) {
        last_sample = Clock::now();
        const double arrived = SecondsSince(t0) * time_scale_;
        for (size_t k = before; k < samples.size(); ++k) {
          const double counter_time = double(uint32_t(samples[k].counter - samples.front().counter)) / rate;
          min_latency = std::min(min_latency, arrived - counter_time);
        }
      }
      if (samples.size() < need && SecondsSince(last_sample) > std::max(2.0, 50.0 / rate / time_scale_))
        return MakeError(Error::Code::kTimeout, "the block stream went silent for " +
                                                    std::to_string(SecondsSince(last_sample)) + " s");
      // One encoder read per `angle_every` samples received, stamped with the
      // host time of the read (converted to stand time after the dwell).
      while (!samples.empty() && next_angle_at < samples.size() && !angles_done(angles.size())) {
        const double asked = SecondsSince(t0);
        auto reading = turntable_->ReadAngles();
        if (!reading.ok()) {
          if (++angle_errors > 5) return MakeError(Error::Code::kIo, "encoders unreadable: " + reading.error().message);
          break;
        }
        angles.push_back({(asked + SecondsSince(t0)) / 2, reading->angles});
        next_angle_at += angle_every;
      }
      if (SecondsSince(t0) > 3 * dwell_wall + 10)
        return MakeError(Error::Code::kTimeout, std::string(with_angles ? "acquisition" : "block settling") +
                                                    " took more than 3× its stand time in wall time");
      Tick();
    }
    samples.resize(need);
    series = PositionSeries{};
    const uint32_t c0 = samples.front().counter;
    for (const auto& s : samples) {
      series.accel_t_s.push_back(double(uint32_t(s.counter - c0)) / rate);
      for (int k = 0; k < 3; ++k) series.accel[k].push_back(s.reading[k]);
      series.temperature_c.push_back(s.temperature_c);
    }
    if (!std::isfinite(min_latency)) min_latency = 0;
    for (const auto& [host_s, a] : angles) {
      series.angle_t_s.push_back(host_s * time_scale_ - min_latency);
      series.alpha_deg.push_back(a.alpha_deg);
      series.beta_deg.push_back(a.beta_deg);
    }
    return OkStatus();
  }

  // ---- commands, signals, safety -------------------------------------------
  bool AbortWanted() const {
    return commands_.abort_requested() || (ctx_.stop_requested && ctx_.stop_requested->load());
  }

  // Pause/resume/abort between positions. False: the run must end now.
  bool HandleCommands() {
    bool paused = false;
    while (true) {
      if (ctx_.stop_requested && ctx_.stop_requested->load()) {
        SafeStop("stopped by a signal; start again with the same data directory to resume", RunState::kRunning);
        return false;
      }
      if (commands_.abort_requested()) {
        SafeStop("aborted by the operator", RunState::kAborted);
        return false;
      }
      auto cmd = paused ? commands_.WaitPop(std::chrono::milliseconds(200)) : commands_.TryPop();
      if (cmd) {
        if (cmd->kind == ControlCommandKind::kPause && !paused) {
          paused = true;
          turntable_->Stop();
          store_->MarkState(RunState::kPaused);
          Log(EventLevel::kInfo, "paused by the operator" + (cmd->reason.empty() ? "" : ": " + cmd->reason));
          SetPhase(RunPhase::kPaused, "paused");
        } else if (cmd->kind == ControlCommandKind::kResume && paused) {
          paused = false;
          store_->MarkState(RunState::kRunning);
          Log(EventLevel::kInfo, "resumed by the operator");
          if (auto s = turntable_->Enable(); !s.ok()) Warn("enable after resume: " + s.error().message);
        }
      }
      if (!paused) return true;
      Tick();
    }
  }

  // An operator's abort or a signal arrived during a step: end the run safely,
  // aborted (operator) or still resumable (signal).
  void StopForRequest() {
    if (stopped_) return;
    if (commands_.abort_requested()) SafeStop("aborted by the operator", RunState::kAborted);
    else SafeStop("stopped by a signal; start again with the same data directory to resume", RunState::kRunning);
  }

  void SafeStop(const std::string& reason, RunState state) {
    stopped_ = true;
    std::string axes = "axes stopped";
    if (turntable_) {  // axes first
      if (auto s = StopAxes(); !s.ok()) axes = "could not command the axes to stop: " + s.error().message;
    } else {
      axes = "axes stopped (never connected)";
    }
    summary_.state = state;
    summary_.message = reason;
    if (store_) {
      store_->MarkState(state, state == RunState::kRunning ? "" : reason);
      store_->AddEvent(state == RunState::kRunning ? EventLevel::kWarning : EventLevel::kError, reason);
      store_->AddEvent(EventLevel::kInfo, axes);
    }
    spdlog::error("{}", reason);
    SetPhase(state == RunState::kAborted ? RunPhase::kAborted : state == RunState::kRunning ? RunPhase::kStopping : RunPhase::kFailed, reason);
  }

  // ---- the end ------------------------------------------------------------
  void Conclude() {
    SetPhase(RunPhase::kComputing, "computing estimates");
    if (summary_.failed_positions > 0) {
      const std::string reason = std::to_string(summary_.failed_positions) +
                                 " position(s) failed their checks after " + std::to_string(config_.run.max_attempts) +
                                 " attempts; no estimate uses them, so the calibration is incomplete (see report)";
      BuildReport(config_, *store_, plan_);
      SafeStop(reason, RunState::kFailed);
      return;
    }
    // A measurement the position checks passed can still be wrong (a step
    // of the block's offset between two dwells, a creep the encoders were
    // read too late to see). The consistency check finds it after estimation;
    // the position the others predict worst (largest deletion residual) is
    // then measured again and the estimates recomputed, up to
    // run.consistency_remeasure times, before the run is failed as
    // inconsistent.
    ReportOutcome report;
    for (int round = 0;; ++round) {
      report = BuildReport(config_, *store_, plan_);
      if (!report.ok) {
        SafeStop("estimation: " + report.message, RunState::kFailed);
        return;
      }
      const estimator::EstimationResult& est = report.estimation;
      const Consistency consistency = CheckConsistency(est);
      if (consistency.checked) {
        char line[300];
        std::snprintf(line, sizeof line,
                      "consistency with sigma: sigma_min / sigma = %.3f over %d measurements (fine stage: %d "
                      "iterations, linearisation remainder <= %.2g sigma)",
                      est.consistency.ratio, est.consistency.measurements, est.fine.iterations,
                      est.fine.remainder_max_sigma);
        Log(EventLevel::kInfo, line);
        board_.Update([&](StatusSnapshot& s) { s.consistency_ratio = est.consistency.ratio; });
      }
      if (est.Trustworthy()) break;
      const std::string problem = est.Problem();
      if (!consistency.remeasurable) {
        SafeStop(problem, RunState::kFailed);
        MarkReportFailed(report.report_dir, problem);
        return;
      }
      if (round >= config_.run.consistency_remeasure) {
        SafeStop(problem + " (after measuring " + std::to_string(round) + " position(s) again)", RunState::kFailed);
        MarkReportFailed(report.report_dir, problem);
        return;
      }
      if (!RemeasureForConsistency(consistency, problem, round)) return;
    }
    turntable_->Stop();
    store_->MarkState(RunState::kCompleted);
    store_->AddEvent(EventLevel::kInfo, "completed; report in " + report.report_dir);
    summary_.completed = true;
    summary_.state = RunState::kCompleted;
    summary_.message = "report in " + report.report_dir;
    board_.Update([&](StatusSnapshot& s) { s.last_report_dir = report.report_dir; });
    SetPhase(RunPhase::kCompleted, "completed");
    if (ctx_.foreground) PrintEstimates(report);
  }

  // The guaranteed bounds hold only if every averaged measurement is within σ
  // of the exact model. The estimator's consistency test (a Chebyshev LP,
  // docs/estimator.md §Consistency) decides that on every usable measurement,
  // with or without the coarse stage. When it fails, or the coarse fit names
  // an outlier, one position is measured again per round: among the positions
  // at the Chebyshev maximum (and the coarse outlier), the one the others
  // predict worst (largest deletion residual) not yet measured again — the
  // largest residual is often not where the error is.
  struct Consistency {
    bool checked = false;
    bool remeasurable = false;  // a measurement error could explain the problem
    int suspect_index = -1;     // the position to measure again (0-based plan index)
    double suspect_deletion_residual = 0;  // in units of sigma
  };
  std::set<int> remeasured_for_consistency_;

  Consistency CheckConsistency(const estimator::EstimationResult& est) {
    Consistency c;
    c.checked = est.consistency.checked;
    std::vector<int> candidates;
    if (est.consistency.checked && !est.consistency.consistent) candidates = est.consistency.active_positions;
    if (est.coarse_outlier_position >= 0) candidates.push_back(est.coarse_outlier_position);
    c.remeasurable = !candidates.empty();
    double best = -1;
    for (int pos : candidates) {
      if (pos < 0 || remeasured_for_consistency_.count(pos)) continue;
      double d = 0;
      for (const auto& r : est.residuals)
        if (r.plan_index == pos && std::isfinite(r.deletion_residual_sigma)) d = r.deletion_residual_sigma;
      if (d > best) {
        best = d;
        c.suspect_index = pos;
        c.suspect_deletion_residual = d;
      }
    }
    return c;
  }

  // Measures the suspect position (Consistency::suspect_index) again (up to
  // run.max_attempts attempts); its newest passed attempt then replaces the
  // suspect one in the estimates — both stay in the store. False when the run
  // must end now (stopped, fatal, or the position no longer passes).
  bool RemeasureForConsistency(const Consistency& c, const std::string& problem, int round) {
    const auto it = std::find_if(planned_.begin(), planned_.end(),
                                 [&](const PlannedPosition& p) { return p.index == c.suspect_index; });
    if (it == planned_.end()) {
      SafeStop(problem + "; every position that could explain it was measured again already", RunState::kFailed);
      return false;
    }
    remeasured_for_consistency_.insert(it->index);
    char why[160] = "";
    if (c.suspect_deletion_residual > 0)
      std::snprintf(why, sizeof why, "; the other positions predict it worst: deletion residual %.1f sigma",
                    c.suspect_deletion_residual);
    Log(EventLevel::kWarning, problem + ": measuring position " + std::to_string(it->index + 1) + " again" + why +
                                  " (" + std::to_string(round + 1) + " of run.consistency_remeasure " +
                                  std::to_string(config_.run.consistency_remeasure) + ")");
    auto attempts = store_->AttemptCount(it->index);
    if (!attempts.ok()) {
      SafeStop("store unreadable: " + attempts.error().message, RunState::kFailed);
      return false;
    }
    int attempt = attempts.value();
    const Attempts result =
        AttemptUntilPassed(*it, int(it - planned_.begin()) + 1, attempt, attempt + config_.run.max_attempts);
    if (result == Attempts::kStop) return false;
    if (result == Attempts::kPassed) {
      ++summary_.remeasured;
      return true;
    }
    SafeStop(problem + "; position " + std::to_string(it->index + 1) + ", measured again for that, failed its checks " +
                 std::to_string(config_.run.max_attempts) + " times (last: " + LastFailureOf(it->index) + ")",
             RunState::kFailed);
    return false;
  }

  void MarkReportFailed(const std::string& dir, const std::string& reason) {
    const fs::path file = fs::path(dir) / "report.yaml";
    try {
      YAML::Node report = YAML::LoadFile(file.string());
      report["metadata"]["state"] = "failed";
      report["metadata"]["failure_reason"] = reason;
      YAML::Emitter out;
      out << report;
      std::string error;
      if (!WriteTextFile(file, std::string(out.c_str()) + "\n", error)) Warn(error);
    } catch (const std::exception& e) {
      Warn(std::string("cannot mark the report failed: ") + e.what());
    }
  }

  void PrintEstimates(const ReportOutcome& r) {
    const bool truth = !r.truth.empty();
    std::printf("\n%-24s %5s %14s %10s %22s %14s %12s%s\n", "parameter", "unit", "estimate", "bound",
                "a-posteriori interval", truth ? "true value" : "", truth ? "|error|" : "", truth ? "  inside" : "");
    int inside = 0;
    for (const auto& e : r.estimates) {
      double t = std::nan("");
      for (const auto& [name, value] : r.truth)
        if (name == e.name) t = value;
      const double bound = e.guaranteed_error.value_or(std::nan(""));
      char post[40] = "";
      if (e.a_posteriori)
        std::snprintf(post, sizeof post, "%12.5e ± %.2e", e.a_posteriori->estimate, e.a_posteriori->half_width);
      const bool ok = std::abs(e.estimate - t) <= bound &&
                      (!e.a_posteriori || std::abs(e.a_posteriori->estimate - t) <= e.a_posteriori->half_width);
      inside += ok;
      if (truth)
        std::printf("%-24s %5s %14.6e %10.3e %22s %14.6e %12.3e  %s\n", e.name.c_str(), e.unit.c_str(), e.estimate,
                    bound, post, t, std::abs(e.estimate - t), ok ? "yes" : "NO");
      else
        std::printf("%-24s %5s %14.6e %10.3e %22s\n", e.name.c_str(), e.unit.c_str(), e.estimate, bound, post);
    }
    const auto& c = r.estimation.consistency;
    if (truth)
      std::printf("\n%d of %zu estimates lie within their guaranteed bounds (and a-posteriori intervals) of the "
                  "simulator's truth.\n", inside, r.estimates.size());
    if (c.checked)
      std::printf("Consistency: sigma_min / sigma = %.3f (%d measurements; <= 1: every measurement fits the model "
                  "within sigma). Fine stage: %d iteration(s), linearisation remainder <= %.2g sigma.\n",
                  c.ratio, c.measurements, r.estimation.fine.iterations, r.estimation.fine.remainder_max_sigma);
    std::printf("Coarse calibration %s. Report: %s/report.html\n", r.coarse_applied ? "was applied" : "was not needed", r.report_dir.c_str());
  }

  RunSummary Finish(Clock::time_point t0) {
    if (turntable_) {
      if (stopped_) turntable_->Stop();  // SafeStop insisted already: once more, quietly
      else StopAxes();
    }
    if (server_) server_->Stop();
    if (sim_) sim_->Stop();
    summary_.wall_seconds = SecondsSince(t0);
    return summary_;
  }

  // ---- helpers ------------------------------------------------------------
  void Tick() {
    if (ctx_.notifier) ctx_.notifier->KickWatchdogIfDue();
  }
  void SetPhase(RunPhase phase, const std::string& text) {
    board_.Update([&](StatusSnapshot& s) {
      s.phase = phase;
      s.updated_utc = UtcNowIso8601();
      if (turntable_) s.turntable = turntable_->Stats();
      if (block_) s.block = block_->Stats();
      if (phase == RunPhase::kFailed || phase == RunPhase::kAborted) s.last_error = text;
    });
    if (ctx_.notifier) ctx_.notifier->SetStatus(std::string(ToString(phase)) + ": " + text);
    Tick();
  }
  void Log(EventLevel level, const std::string& text) {
    if (store_) store_->AddEvent(level, text);
    if (level == EventLevel::kError) spdlog::error("{}", text);
    else if (level == EventLevel::kWarning) spdlog::warn("{}", text);
    else spdlog::info("{}", text);
  }
  void Warn(const std::string& text) { Log(EventLevel::kWarning, text); }
  template <typename... Args>
  void Print(const char* format, Args... args) {
    if (!ctx_.foreground) return;
    std::printf(format, args...);
    std::fflush(stdout);
  }

  const DaemonConfig& config_;
  const RunContext& ctx_;
  RunSummary summary_;
  estimator::Plan plan_;
  std::string plan_provenance_;  // where a new run's plan came from (ComputeRunPlan)
  BenchTimer bench_;             // what the attempts took (bench_time.yaml)
  std::vector<PlannedPosition> planned_;
  std::unique_ptr<RunStore> store_;
  std::unique_ptr<SimulatorProcess> sim_;
  std::unique_ptr<drivers::ModbusTurntable> turntable_;
  std::unique_ptr<drivers::SerialBlock> block_;
  StatusBoard board_;
  CommandQueue commands_;
  std::unique_ptr<ControlServer> server_;
  double time_scale_ = 1.0;
  bool stopped_ = false;
  int consecutive_failed_ = 0;
};

}  // namespace

std::string RunSummary::BriefReport() const {
  char buf[400];
  std::snprintf(buf, sizeof buf, "%s: run %s, %d positions (%d measured now, %d resumed, %d re-measured, %d failed), %.1f s%s%s",
                ToString(state), run_id.c_str(), positions_total, positions_measured_now, positions_resumed, remeasured,
                failed_positions, wall_seconds, message.empty() ? "" : "; ", message.c_str());
  return buf;
}

RunSummary ExecuteRun(const DaemonConfig& config, const RunContext& context) {
  return RunLoop(config, context).Execute();
}

}  // namespace standcal::daemon
