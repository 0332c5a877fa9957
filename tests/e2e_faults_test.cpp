// The fast subset of the fault-injection campaign (tests/fault_campaign.cpp,
// docs/reliability.md): each fault class injected once (several classes that
// the daemon recovers from share a run, at different moments), asserting
// recovery with every estimate inside its bound, or a safe stop; the store
// passes integrity_check and holds every position the run reported stored.
#include <catch2/catch.hpp>

#include <functional>

#include "fault_injection.hpp"

using namespace e2e;
using fi::Knob;

namespace {

struct Case {
  fs::path dir, config, data;
};

Case Prepare(const std::string& name, const std::function<void(YAML::Node&)>& edit) {
  Case c;
  c.dir = TempDir("faults-" + name);
  YAML::Node y = fi::BaseConfig();
  if (edit) edit(y);
  c.config = fi::Write(y, c.dir / "config.yaml");
  c.data = c.dir / "data";
  return c;
}

fi::Verdict RunAndJudge(const Case& c) {
  const int code = fi::RunStandcal(c.config, c.data, c.dir / "log");
  return fi::Judge(c.data, code, {ReadFile(c.dir / "log")});
}

void ExpectRecovered(const Case& c, int injections) {
  const fi::Verdict v = RunAndJudge(c);
  INFO(v.Brief() << "\n" << ReadFile(c.dir / "log"));
  CHECK(v.injections_fired == injections);
  CHECK(v.integrity_ok);
  CHECK(v.missing == 0);
  CHECK(v.reported_stored >= 52);
  CHECK(v.recovered());
  fs::remove_all(c.dir);
}

void ExpectStoppedSafely(const Case& c, const std::string& reason_has) {
  const fi::Verdict v = RunAndJudge(c);
  INFO(v.Brief() << "\n" << ReadFile(c.dir / "log"));
  CHECK(v.exit_code == 1);
  CHECK(v.integrity_ok);
  CHECK(v.missing == 0);
  CHECK(v.state == "failed");
  CHECK(v.reason.find(reason_has) != std::string::npos);
  CHECK(v.axes_stopped);
  CHECK(v.stopped_safely());
  fs::remove_all(c.dir);
}

}  // namespace

TEST_CASE("faults: Modbus TCP timeouts, exception replies, disconnects and refused reconnects are survived", "[e2e][faults]") {
  ExpectRecovered(Prepare("modbus", [](YAML::Node& y) {
                    fi::Schedule(y, {{60, "drop_requests", 2},
                                     {250, "exception_replies", 3},
                                     {450, "disconnect_ms", 300},
                                     {700, "disconnect_ms", 2500},
                                     {900, "response_delay_ms", 800},
                                     {905, "response_delay_ms", 0}});
                  }),
                  5);
}

TEST_CASE("faults: Modbus RTU replies with bad CRCs are survived", "[e2e][faults]") {
  ExpectRecovered(Prepare("crc", [](YAML::Node& y) {
                    y["hardware"]["simulator"]["modbus"]["transport"] = "rtu";
                    fi::Schedule(y, {{100, "corrupt_crc", 2}, {600, "corrupt_crc", 4}});
                  }),
                  2);
}

TEST_CASE("faults: serial garbage, dropped frames, a frozen stream and the port disappearing are survived", "[e2e][faults]") {
  ExpectRecovered(Prepare("serial", [](YAML::Node& y) {
                    fi::Schedule(y, {{80, "garbage_bytes_s", 3000},
                                     {120, "garbage_bytes_s", 0},
                                     {300, "drop_frames", 30},
                                     {500, "freeze_ms", 40000},
                                     {750, "block_port_gone_ms", 1500}});
                  }),
                  4);
}

TEST_CASE("faults: a drive fault, creep after settling, vibration and extra drift are re-measured", "[e2e][faults]") {
  ExpectRecovered(Prepare("stand-block", [](YAML::Node& y) {
                    fi::Schedule(y, {{90, "drive_fault", 1},
                                     {300, "creep_mdeg_s", 20},
                                     {330, "creep_mdeg_s", 0},
                                     {550, "vibration_ug", 3000},
                                     {570, "vibration_ug", 0},
                                     {800, "extra_drift_ug_s", 100},
                                     {820, "extra_drift_ug_s", 0}});
                  }),
                  4);
}

// A constant offset of 500 µg (25 σ) on the block for exactly one position
// (knob 116: from the end of one move to the end of the next), set at a
// moment in the middle of the run. The offset does not change within the
// dwell, so the attempt passes every per-position check; only the consistency
// check after estimation can see it. The deletion residuals point at that
// position, it is measured again (run.consistency_remeasure), and the run
// completes with every estimate inside its bound.
TEST_CASE("faults: an offset step no position check can see is found by the consistency check and re-measured", "[e2e][faults]") {
  const Case c = Prepare("offset", [](YAML::Node& y) { fi::Schedule(y, {{400, "offset_next_position_ug", 500}}); });
  const fi::Verdict v = RunAndJudge(c);
  const std::string log = ReadFile(c.dir / "log");
  INFO(v.Brief() << "\n" << log);
  CHECK(v.injections_fired == 1);
  CHECK(v.integrity_ok);
  CHECK(v.missing == 0);
  CHECK(v.recovered());
  CHECK(log.find("the measurements are inconsistent with sigma: the smallest sigma any parameter vector fits") != std::string::npos);
  CHECK(log.find("again; the other positions predict it worst") != std::string::npos);
  // One biased position: the first position measured again is the right one.
  CHECK(log.find("(2 of run.consistency_remeasure") == std::string::npos);
  fs::remove_all(c.dir);
}

// The same with run.consistency_remeasure: 0: the run stops safely with the
// reason instead of reporting estimates the data contradict.
TEST_CASE("faults: with consistency_remeasure 0 the same offset step stops the run safely as inconsistent", "[e2e][faults]") {
  ExpectStoppedSafely(Prepare("offset-no-remeasure",
                              [](YAML::Node& y) {
                                y["run"]["consistency_remeasure"] = 0;
                                fi::Schedule(y, {{400, "offset_next_position_ug", 500}});
                              }),
                      "the measurements are inconsistent with sigma");
}

TEST_CASE("faults: an e-stop stops the run safely, never released by software", "[e2e][faults]") {
  ExpectStoppedSafely(Prepare("estop", [](YAML::Node& y) { fi::Schedule(y, {{400, "estop", 1}}); }), "emergency stop");
}

TEST_CASE("faults: an axis stalling short of its target stops the run safely", "[e2e][faults]") {
  ExpectStoppedSafely(Prepare("stall", [](YAML::Node& y) {
                        fi::Schedule(y, {{0, "stall_axis", 1}, {300, "stall_mdeg", 100}});
                      }),
                      "missed target");
}

// Finding 11: a warm-up of 20 mm/s² re-triggered by every move, τ = 6 s. Without
// the block settle the dwell (which starts a few τ after the move) sees a
// residual offset: either the checks fail every attempt and the run stops, or
// (smaller residuals) the run "completes" with bias estimates outside their
// bounds. With run.block_settle_* it must complete with all 18 inside.
namespace {
// A warm-up of 20 mm/s² after every move with time constant tau_s, and the
// block settle of the fault campaign.
std::function<void(YAML::Node&)> WarmupAfterEveryMove(double tau_s) {
  return [tau_s](YAML::Node& y) {
    auto w = y["hardware"]["simulator"]["block"]["warmup"];
    w["amplitude"] = 0.03;
    w["after_move"] = 0.02;
    w["tau_s"] = tau_s;
    fi::BlockSettleForWarmup(y);
  };
}
}  // namespace

TEST_CASE("faults: a warm-up re-triggered by every move is waited out by the block settle", "[e2e][faults]") {
  ExpectRecovered(Prepare("warmup", WarmupAfterEveryMove(6.0)), 0);
}

// The same block settle with a transient far slower than configured for
// (τ = 60 s): consecutive windows keep changing, every attempt fails with the
// reason, and run.max_consecutive_failed stops the run safely.
TEST_CASE("faults: a warm-up that never settles stops the run safely after a few positions", "[e2e][faults]") {
  ExpectStoppedSafely(Prepare("warmup-slow", WarmupAfterEveryMove(60.0)), "in a row failed");
}

TEST_CASE("faults: SIGKILL mid-run, then resume: nothing reported stored is lost, the run completes", "[e2e][faults]") {
  Case c = Prepare("kill", {});
  std::vector<std::string> logs;
  const pid_t pid = Spawn({"run", "--config", c.config.string(), "--data-dir", c.data.string()}, c.dir / "log0");
  REQUIRE(WaitFor([&] { return fi::ReportedStored(ReadFile(c.dir / "log0")).size() >= 10; }, 60));
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  logs.push_back(ReadFile(c.dir / "log0"));
  const fi::Verdict mid = fi::Judge(c.data, 1, logs);
  INFO(mid.Brief());
  CHECK(mid.integrity_ok);
  CHECK(mid.missing == 0);
  const int code = fi::RunStandcal(c.config, c.data, c.dir / "log1");
  logs.push_back(ReadFile(c.dir / "log1"));
  const fi::Verdict v = fi::Judge(c.data, code, logs);
  INFO(v.Brief() << "\n" << logs[1]);
  CHECK(v.recovered());
  fs::remove_all(c.dir);
}

TEST_CASE("faults: a read-only data directory at resume, and a full disk mid-run, stop safely and the run then resumes", "[e2e][faults]") {
  if (geteuid() != 0) {
    WARN("not root: cannot mount a tmpfs; skipped");
    return;
  }
  Case c = Prepare("readonly", {});
  c.data = c.dir / "mnt";
  REQUIRE(fi::MountTmpfs(c.data, 8 << 20) == "");
  struct Unmounter {
    fs::path dir;
    ~Unmounter() {
      fi::Unmount(dir);  // the bind mount if a REQUIRE left it, then the tmpfs
      fi::Unmount(dir);
      std::error_code ec;
      fs::remove_all(dir.parent_path(), ec);
    }
  } unmount{c.data};
  std::vector<std::string> logs;
  // An unfinished run...
  pid_t pid = Spawn({"run", "--config", c.config.string(), "--data-dir", c.data.string()}, c.dir / "log0");
  REQUIRE(WaitFor([&] { return fi::ReportedStored(ReadFile(c.dir / "log0")).size() >= 5; }, 60));
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  logs.push_back(ReadFile(c.dir / "log0"));
  // ...cannot be resumed on a read-only directory: refused with the reason, nothing touched.
  REQUIRE(fi::BindReadOnly(c.data) == "");
  int code = fi::RunStandcal(c.config, c.data, c.dir / "log1");
  fi::Unmount(c.data);  // the bind mount
  const std::string log1 = ReadFile(c.dir / "log1");
  INFO(log1);
  CHECK(code == 1);
  CHECK(log1.find("not writable") != std::string::npos);
  CHECK(log1.find("read-only") != std::string::npos);
  fi::Verdict v = fi::Judge(c.data, code, logs);
  CHECK(v.integrity_ok);
  CHECK(v.missing == 0);
  // Resumed, the disk fills up mid-run: the store refuses the write, the run stops.
  pid = Spawn({"run", "--config", c.config.string(), "--data-dir", c.data.string()}, c.dir / "log2");
  REQUIRE(WaitFor([&] { return fi::ReportedStored(ReadFile(c.dir / "log2")).size() >= 5; }, 60));
  fi::FillUntilFree(c.data, 0);
  code = WaitExit(pid, 120);
  logs.push_back(ReadFile(c.dir / "log2"));
  INFO(logs.back());
  CHECK(code == 1);
  CHECK(logs.back().find("full") != std::string::npos);
  v = fi::Judge(c.data, code, logs);
  INFO(v.Brief());
  CHECK(v.integrity_ok);
  CHECK(v.missing == 0);
  // Space back: the same run continues and completes.
  fs::remove(c.data / "filler");
  const fs::path first_run = RunDir(c.data);
  const auto before = fi::RunDirs(c.data);
  code = fi::RunStandcal(c.config, c.data, c.dir / "log3");
  logs.push_back(ReadFile(c.dir / "log3"));
  // Resumed (the full disk kept the store from recording the failure), or a
  // new run if it did record it (a failed run is not resumed).
  const fs::path newest = fi::NewRunDir(c.data, before);
  v = newest == first_run ? fi::JudgeRun(newest, code, logs) : fi::JudgeRun(newest, code, {logs.back()});
  INFO(v.Brief() << "\n" << logs.back());
  CHECK(v.recovered());
}

TEST_CASE("faults: a corrupt store at start is refused, naming the file, untouched and a missing one is skipped", "[e2e][faults]") {
  Case c = Prepare("corrupt", {});
  const pid_t pid = Spawn({"run", "--config", c.config.string(), "--data-dir", c.data.string()}, c.dir / "log0");
  REQUIRE(WaitFor([&] { return fi::ReportedStored(ReadFile(c.dir / "log0")).size() >= 3; }, 60));
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  const fs::path run = RunDir(c.data);
  const fs::path db = run / "run.sqlite";
  {
    auto s = standcal::daemon::RunStore::Open(run.string());  // checkpoints the WAL on close
    REQUIRE(s.ok());
  }
  for (const char* suffix : {"-wal", "-shm"}) fs::remove(db.string() + suffix);
  {
    std::fstream f(db, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(0);
    f << "this is not a database";
  }
  const std::string before = fi::Sha(db);
  const int code = fi::RunStandcal(c.config, c.data, c.dir / "log1");
  const std::string log1 = ReadFile(c.dir / "log1");
  INFO(log1);
  CHECK(code == 1);
  CHECK(log1.find(db.string()) != std::string::npos);
  CHECK(fi::Sha(db) == before);
  int runs = 0;
  for (const auto& e : fs::directory_iterator(c.data)) runs += e.is_directory();
  CHECK(runs == 1);
  // Missing: the directory without a store is ignored and a new run completes.
  fs::remove(db);
  const auto dirs_before = fi::RunDirs(c.data);
  const int fresh = fi::RunStandcal(c.config, c.data, c.dir / "log2");
  const fi::Verdict v = fi::JudgeRun(fi::NewRunDir(c.data, dirs_before), fresh, {ReadFile(c.dir / "log2")});
  INFO(v.Brief() << "\n" << ReadFile(c.dir / "log2"));
  CHECK(v.recovered());
  CHECK(fs::exists(run / "plan.yaml"));  // the old directory is left for a person to look at
  fs::remove_all(c.dir);
}
