#include "run_plan.hpp"

#include "run_accuracy.hpp"
#include "standcal/planning/accuracy_record.hpp"
#include "standcal/planning/verification_positions.hpp"
#include "standcal/run/run_plan_source.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "standcal/common/atomic_file.hpp"
#include "standcal/version.hpp"

namespace standcal::run {

namespace {

namespace fs = std::filesystem;

// The data directory must take new files (a read-only mount would otherwise
// surface as an obscure SQLite error about the store).
Status DataDirWritable(const RunSession& s) {
  const fs::path probe = fs::path(s.context.data_dir) / (".standcal-write-test-" + std::to_string(::getpid()));
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) {
    const int err = errno;
    return MakeError(Error::Code::kIo, "the data directory " + s.context.data_dir + " is not writable (" +
                                           std::strerror(err) +
                                           (err == EROFS    ? ": a read-only file system"
                                            : err == ENOSPC ? ": the disk is full"
                                                            : "") +
                                           "); nothing was changed — make it writable and start again to continue");
  }
  ::close(fd);
  ::unlink(probe.c_str());
  return OkStatus();
}

std::string RunIdOf(const store::RunStore& store) {
  auto m = store.Metadata();
  return m.ok() ? m.value().run_id : fs::path(store.run_dir()).filename().string();
}

// The store is the session's from here on, also when the run's plan cannot
// be read (the run's end still reports what it holds).
Status ResumeRun(RunSession& s, const std::string& dir, RunPlan& run) {
  auto opened = store::RunStore::Open(dir);
  if (!opened.ok()) return opened.error();
  s.store = std::make_unique<store::RunStore>(std::move(opened).value());
  const std::string plan_file = (fs::path(s.store->run_dir()) / "plan.yaml").string();
  try {
    run.plan = estimator::PlanFromYaml(config::Section::LoadFile(plan_file), s.config.plan);
  } catch (const config::ConfigError& e) {
    return MakeError(Error::Code::kInvalidArgument,
                     std::string("cannot resume: the run's plan is unreadable: ") + e.what());
  } catch (const std::exception& e) {
    return MakeError(Error::Code::kInvalidArgument,
                     "cannot resume: the run's plan " + plan_file + " is unreadable: " + e.what());
  }
  // An accuracy-driven run continues with the σ and dwell it chose.
  if (Status st = planning::ApplyStoredAccuracyChoice(s.config, s.store->run_dir()); !st.ok())
    return MakeError(st.error().code, "cannot resume: " + st.error().message);
  if (s.config.accuracy) {
    auto choice = planning::LoadAccuracyChoice(s.store->run_dir());
    if (choice.ok()) run.accuracy = std::move(choice).value();
    run.plan.options.sigma = s.config.plan.sigma;
  }
  auto meta = s.store->Metadata();
  const std::string why =
      meta.ok() && !meta->failure_reason.empty() ? " (it had stopped: " + meta->failure_reason + ")" : "";
  s.Log(store::EventLevel::kInfo, "resuming run " + RunIdOf(*s.store) + " in " + s.store->run_dir() + why);
  if (auto st = s.store->MarkState(store::RunState::kRunning); !st.ok())
    s.Warn("cannot mark the run running: " + st.error().message);
  return OkStatus();
}

Status CreateRun(RunSession& s, RunPlan& run) {
  const settings::DaemonConfig& c = s.config;
  if (c.accuracy) {
    if (Status chosen = ChooseRunForAccuracy(s, run); !chosen.ok()) return chosen;
  } else if (c.plan_from_file) {
    run.plan = *c.plan_from_file;
  } else {
    s.Print("Computing the optimal plan ({}, grid step {:g}°/{:g}°)...\n", estimator::ToString(c.plan.convention),
            c.plan.grid.alpha.step_deg, c.plan.grid.beta.step_deg);
    run.plan = ComputeRunPlan(c, s.context.data_dir, run.provenance);
    if (!run.plan.summary.ok) return MakeError(Error::Code::kInvalidArgument, "plan: " + run.plan.summary.message);
    s.Print("{}\n", run.plan.summary.BriefReport());
  }
  OrderForRun(run.plan, c);
  std::vector<store::PlannedPosition> planned;
  for (size_t i = 0; i < run.plan.positions.size(); ++i)
    planned.push_back({int(i), run.plan.positions[i].alpha_deg, run.plan.positions[i].beta_deg});
  // The verification positions go into the store after the plan's (indices
  // from the plan's size on): measured last, resumed like any other, never
  // estimated from (verification.hpp).
  std::string verify_line;
  if (c.verify.positions > 0) {
    const planning::VerificationPositions v =
        planning::ChooseVerificationPositions(c.plan.grid, run.plan.positions, c.verify.positions, c.plan.motion);
    if (!v.error.empty()) return MakeError(Error::Code::kInvalidArgument, v.error);
    for (const auto& [alpha, beta] : v.positions) planned.push_back({int(planned.size()), alpha, beta});
    verify_line = fmt::format(
        "{} verification positions after the plan's, at least {:.1f}° from every plan position and each other",
        v.positions.size(), v.min_separation_deg);
  }
  settings::RunStoreOptions store_options = c.store;
  store_options.data_dir = s.context.data_dir;
  store::NewRun new_run;
  new_run.config_text = c.text;
  new_run.software_version = kVersion;
  new_run.block_serial = c.run.block_serial;
  new_run.stand = settings::StandName(c.hardware, c.run.stand);
  new_run.run_id = store::MakeRunId();
  const fs::path new_dir = fs::path(s.context.data_dir) / new_run.run_id;
  const bool existed = fs::exists(new_dir);
  auto created = store::RunStore::Create(store_options, new_run, planned);
  if (!created.ok()) {
    std::string message = created.error().message;
    // A store half-written on a full disk would block every later start
    // ("cannot inspect run"): remove what this attempt created (it holds no
    // measurement).
    std::error_code ec;
    if (!existed && fs::exists(new_dir, ec)) {
      fs::remove_all(new_dir, ec);
      message += ec ? "; the partial run directory " + new_dir.string() + " could not be removed: " + ec.message()
                    : "; the partial run directory was removed";
    }
    return MakeError(created.error().code, message);
  }
  s.store = std::make_unique<store::RunStore>(std::move(created).value());
  if (auto st = WriteFileAtomically(fs::path(s.store->run_dir()) / "plan.yaml", estimator::PlanToYaml(run.plan));
      !st.ok()) {
    // Without its plan the run can never be resumed, and it holds no
    // measurement yet: remove it rather than leave a run that blocks every
    // later start (its failure could not be recorded on a full disk either).
    s.store.reset();
    std::error_code ec;
    fs::remove_all(new_dir, ec);
    return MakeError(st.error().code, st.error().message + (ec ? "; the new run directory " + new_dir.string() +
                                                                     " could not be removed: " + ec.message()
                                                               : "; the new run directory was removed"));
  }
  if (run.accuracy) {
    if (auto st = planning::WriteAccuracyChoice(s.store->run_dir(), *run.accuracy); !st.ok()) {
      // Without its choice the run could not be resumed or reported with its σ.
      s.store.reset();
      std::error_code ec;
      fs::remove_all(new_dir, ec);
      return MakeError(st.error().code, st.error().message + "; the new run directory was removed");
    }
    s.Log(store::EventLevel::kInfo, run.accuracy->BriefReport());
    for (const std::string& line : run.accuracy->TableLines()) s.Log(store::EventLevel::kInfo, line);
  }
  s.Log(store::EventLevel::kInfo,
        "new run " + RunIdOf(*s.store) + " with " + std::to_string(planned.size()) + " positions");
  if (!verify_line.empty()) s.Log(store::EventLevel::kInfo, verify_line);
  return OkStatus();
}

}  // namespace

Status OpenOrCreateRun(RunSession& s, RunPlan& run) {
  s.Step(RunStep::kPlan, -1);
  if (Status st = DataDirWritable(s); !st.ok()) return st;
  auto unfinished = store::FindUnfinishedRun(s.context.data_dir);
  if (!unfinished.ok()) return unfinished.error();
  if (Status st = unfinished.value() ? ResumeRun(s, *unfinished.value(), run) : CreateRun(s, run); !st.ok()) return st;
  run.run_id = RunIdOf(*s.store);
  run.run_dir = s.store->run_dir();
  auto planned = s.store->Plan();
  if (!planned.ok()) return planned.error();
  run.planned = planned.value();
  auto done = s.store->CompletedPositions();
  run.positions_resumed = done.ok() ? int(done.value().size()) : 0;
  s.board.Update([&](control::StatusSnapshot& b) {
    b.run_id = run.run_id;
    b.positions_total = int(run.planned.size());
    b.positions_done = run.positions_resumed;
    b.phase = control::RunPhase::kConnecting;
  });
  return OkStatus();
}

}  // namespace standcal::run
