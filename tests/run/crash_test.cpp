// A crash (SIGKILL, power cut) at every step, then a restart with the same
// data directory (docs/daemon.md §6, "Resume"): the run continues, nothing
// stored before the crash is lost or changed, and it completes. The crashing
// run is a forked child that ends itself (_exit) at the chosen moment.
#include <map>

#include "runloop_util.hpp"

using namespace runloop;

namespace {

struct Key {
  int index, attempt;
  bool operator<(const Key& o) const { return index != o.index ? index < o.index : attempt < o.attempt; }
};
std::map<Key, MeasuredPosition> Stored(const Harness& h) {
  std::map<Key, MeasuredPosition> out;
  if (h.RunDir().empty()) return out;
  auto store = h.Store();
  REQUIRE(store.IntegrityCheck().ok());
  for (const auto& m : store.MeasuredPositions().value()) out[{m.index, m.attempt}] = m;
  return out;
}

// After the crash: the restart completes the same run and keeps every stored attempt.
void ResumeAndCheck(Harness& h, int child_status) {
  CHECK(child_status == 99);  // the child died where it was told to
  const auto before = Stored(h);
  h.on_step = nullptr;
  h.on_hardware = nullptr;
  const RunSummary s = h.Run();
  INFO(s.BriefReport());
  REQUIRE(s.completed);
  CHECK(h.RunDirs() == 1);
  CHECK(s.positions_resumed + s.positions_measured_now == 52);
  const auto after = Stored(h);
  for (const auto& [key, old] : before) {
    INFO("position " << key.index << " attempt " << key.attempt);
    const auto it = after.find(key);
    REQUIRE(it != after.end());
    for (int k = 0; k < 3; ++k) CHECK(it->second.accel[k].kept.mean == old.accel[k].kept.mean);
    CHECK(it->second.finished_utc == old.finished_utc);
    CHECK(it->second.passed == old.passed);
  }
  CHECK(h.Store().CompletedPositions()->size() == 52);
  CHECK(EstimatesInsideBounds(h.Report()) == 18);
}

// Crashes at the start of the `nth` occurrence (0-based) of `step`.
void CrashAtStep(RunStep step, int nth) {
  Harness h;
  int seen = 0;
  h.on_step = [&](RunStep s, int) {
    if (s == step && seen++ == nth) Harness::Crash();
  };
  ResumeAndCheck(h, h.RunInChild());
}

// Crashes at a moment of the run's virtual time (mid-move, mid-dwell, …).
void CrashAt(double virtual_s) {
  Harness h;
  h.on_hardware = [&](FakeHardware& parts) {
    parts.clock->OnAdvance([virtual_s, clock = parts.clock.get()](WallTime) {
      if (clock->Elapsed().count() >= virtual_s) Harness::Crash();
    });
  };
  ResumeAndCheck(h, h.RunInChild());
}

}  // namespace

TEST_CASE("crash while planning, then restart: a new run completes", "[runloop][crash]") {
  CrashAtStep(RunStep::kPlan, 0);
}
TEST_CASE("crash while connecting, then restart: the run continues", "[runloop][crash]") {
  CrashAtStep(RunStep::kConnect, 0);
}
TEST_CASE("crash at a move (first and 21st position), then restart: the run continues", "[runloop][crash]") {
  CrashAtStep(RunStep::kMove, 0);
  CrashAtStep(RunStep::kMove, 20);
}
TEST_CASE("crash at a settle, then restart: the run continues", "[runloop][crash]") {
  CrashAtStep(RunStep::kSettle, 20);
}
TEST_CASE("crash at a block settle, then restart: the run continues", "[runloop][crash]") {
  CrashAtStep(RunStep::kBlockSettle, 20);
}
TEST_CASE("crash at an acquisition, then restart: the run continues", "[runloop][crash]") {
  CrashAtStep(RunStep::kAcquire, 20);
}
TEST_CASE("crash at a check, then restart: the run continues", "[runloop][crash]") { CrashAtStep(RunStep::kCheck, 20); }
TEST_CASE("crash just before an attempt is stored, then restart: the run continues", "[runloop][crash]") {
  CrashAtStep(RunStep::kStore, 0);
  CrashAtStep(RunStep::kStore, 51);  // the last position
}
TEST_CASE("crash while estimating, then restart: the run concludes", "[runloop][crash]") {
  CrashAtStep(RunStep::kEstimate, 0);
}
TEST_CASE("crash while writing the report, then restart: the run concludes", "[runloop][crash]") {
  CrashAtStep(RunStep::kReport, 0);
}
TEST_CASE("crash at moments inside moves, settles and dwells, then restart: the run continues", "[runloop][crash]") {
  for (double t : {1.0, 3.0, 5.3, 150.2, 300.7}) {
    INFO("crash at " << t << " s of virtual time");
    CrashAt(t);
  }
}

TEST_CASE("a corrupt store at start is refused, naming the file, untouched, a missing one is skipped",
          "[runloop][crash]") {
  Harness h;
  int stored = 0;
  h.on_step = [&](RunStep s, int) {
    if (s == RunStep::kMove && stored++ == 3) Harness::Crash();
  };
  REQUIRE(h.RunInChild() == 99);
  h.on_step = nullptr;
  const fs::path run = h.RunDir();
  const fs::path db = run / "run.sqlite";
  {
    auto s = RunStore::Open(run.string());  // checkpoints the WAL on close
    REQUIRE(s.ok());
  }
  for (const char* suffix : {"-wal", "-shm"}) fs::remove(db.string() + suffix);
  {
    std::fstream f(db, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(0);
    f << "this is not a database";
  }
  auto read = [&] {
    std::ifstream in(db, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string before = read();
  const RunSummary refused = h.Run();
  INFO(refused.BriefReport());
  CHECK_FALSE(refused.completed);
  CHECK(Contains(refused.message, db.string()));
  CHECK(read() == before);
  int dirs = 0;
  for (const auto& e : fs::directory_iterator(h.data())) dirs += e.is_directory();
  CHECK(dirs == 1);
  // Missing: the directory without a store is ignored and a new run completes.
  fs::remove(db);
  const RunSummary fresh = h.Run();
  INFO(fresh.BriefReport());
  CHECK(fresh.completed);
  CHECK(fs::exists(run / "plan.yaml"));  // the old directory is left for a person to look at
}
