// The daemon's run queue (run_queue.hpp): a real SQLite file in a temp dir.
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <fstream>

#include "daemon_test_util.hpp"
#include "standcal/store/run_queue.hpp"

using namespace standcal;
using namespace standcal::store;
using standcal::daemon::testing::TempDir;

namespace {

RunQueue OpenQueue(const TempDir& dir) {
  auto q = RunQueue::Open(dir.path());
  REQUIRE(q.ok());
  return std::move(q).value();
}

std::vector<QueueItemState> States(const RunQueue& q) {
  std::vector<QueueItemState> out;
  for (const QueueItem& i : q.List().value()) out.push_back(i.state);
  return out;
}

using S = QueueItemState;

}  // namespace

TEST_CASE("run queue: submissions are pending in order, repeats numbered, and run one at a time", "[queue]") {
  TempDir dir;
  RunQueue q = OpenQueue(dir);
  auto a = q.Submit("/etc/standcal/a.yaml", 3);
  REQUIRE(a.ok());
  CHECK(a->size() == 3);
  auto b = q.Submit("/etc/standcal/b.yaml", 1);
  REQUIRE(b.ok());
  const auto items = q.List().value();
  REQUIRE(items.size() == 4);
  CHECK(items[0].repeat_index == 1);
  CHECK(items[2].repeat_index == 3);
  CHECK(items[2].repeat_total == 3);
  CHECK(items[3].config_path == "/etc/standcal/b.yaml");
  CHECK(items[3].id > items[2].id);
  CHECK(!items[0].submitted_utc.empty());
  CHECK(q.PendingCount().value() == 4);
  CHECK(States(q) == std::vector<S>{S::kPending, S::kPending, S::kPending, S::kPending});

  // Bad submissions change nothing.
  CHECK_FALSE(q.Submit("relative.yaml", 1).ok());
  CHECK_FALSE(q.Submit("/x.yaml", 0).ok());
  CHECK_FALSE(q.Submit("/x.yaml", kMaxRepeat + 1).ok());
  CHECK(q.List().value().size() == 4);

  const int64_t first = q.NextPending().value()->id;
  CHECK(first == items[0].id);
  REQUIRE(q.Start(first).ok());
  CHECK(q.Running().value()->id == first);
  CHECK(!q.Get(first).value()->started_utc.empty());
  // Never two running; never start an item twice.
  CHECK_FALSE(q.Start(items[1].id).ok());
  CHECK_FALSE(q.Start(first).ok());
  REQUIRE(q.SetRunId(first, "20261216T120000Z-abcd").ok());
  REQUIRE(q.Finish(first, S::kCompleted, "").ok());
  CHECK_FALSE(q.Finish(first, S::kFailed, "twice").ok());  // only a running item finishes
  CHECK_FALSE(q.Running().value().has_value());
  const QueueItem done = q.Get(first).value().value();
  CHECK(done.state == S::kCompleted);
  CHECK(done.run_id == "20261216T120000Z-abcd");
  CHECK(!done.ended_utc.empty());

  REQUIRE(q.Start(items[1].id).ok());
  REQUIRE(q.Finish(items[1].id, S::kFailed, "hardware: no answer").ok());
  CHECK(q.Get(items[1].id).value()->reason == "hardware: no answer");
  CHECK(q.NextPending().value()->id == items[2].id);
  CHECK_FALSE(q.Finish(items[2].id, S::kCompleted, "").ok());  // pending, not running
}

TEST_CASE("run queue: cancel ends a pending item, a running one is left to its run, a finished one is refused",
          "[queue]") {
  TempDir dir;
  RunQueue q = OpenQueue(dir);
  const auto ids = q.Submit("/c.yaml", 3).value();
  REQUIRE(q.Start(ids[0]).ok());
  auto running = q.Cancel(ids[0], "cancelled");
  REQUIRE(running.ok());
  CHECK(*running == S::kRunning);
  CHECK(q.Get(ids[0]).value()->state == S::kRunning);  // the daemon aborts its run, then Finish
  auto pending = q.Cancel(ids[1], "cancelled before it started");
  REQUIRE(pending.ok());
  CHECK(*pending == S::kPending);
  CHECK(q.Get(ids[1]).value()->state == S::kCancelled);
  CHECK(q.Get(ids[1]).value()->reason == "cancelled before it started");
  CHECK(q.NextPending().value()->id == ids[2]);  // a cancelled item never runs
  auto again = q.Cancel(ids[1], "x");
  REQUIRE_FALSE(again.ok());
  CHECK(again.error().message.find("already ended (cancelled)") != std::string::npos);
  auto unknown = q.Cancel(999, "x");
  REQUIRE_FALSE(unknown.ok());
  CHECK(unknown.error().message.find("no queue item 999") != std::string::npos);
  CHECK_FALSE(q.Finish(ids[0], S::kCancelled, "").ok());  // a run ends completed, failed or aborted
  REQUIRE(q.Finish(ids[0], S::kAborted, "aborted by the operator: cancelled").ok());
  CHECK(q.Get(ids[0]).value()->state == S::kAborted);
}

TEST_CASE("run queue: the paused flag and its reason persist", "[queue]") {
  TempDir dir;
  {
    RunQueue q = OpenQueue(dir);
    CHECK_FALSE(q.Flags().value().paused);
    REQUIRE(q.SetPaused(true, "item 3 failed").ok());
  }
  RunQueue q = OpenQueue(dir);
  CHECK(q.Flags().value().paused);
  CHECK(q.Flags().value().pause_reason == "item 3 failed");
  REQUIRE(q.SetPaused(false).ok());
  CHECK_FALSE(q.Flags().value().paused);
  CHECK(q.Flags().value().pause_reason.empty());
}

TEST_CASE("run queue: a process killed mid-run leaves its item running and the rest pending for the next open",
          "[queue]") {
  TempDir dir;
  const pid_t pid = fork();
  if (pid == 0) {
    // The daemon's process: submits, starts the first, records its run, dies
    // without closing anything (as SIGKILL would).
    auto q = RunQueue::Open(dir.path());
    if (!q.ok()) std::_Exit(2);
    auto ids = q->Submit("/k.yaml", 3);
    if (!ids.ok() || !q->Start(ids->front()).ok() || !q->SetRunId(ids->front(), "run-1").ok()) std::_Exit(3);
    std::_Exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  RunQueue q = OpenQueue(dir);
  auto running = q.Running();
  REQUIRE(running.ok());
  REQUIRE(running->has_value());
  CHECK((*running)->run_id == "run-1");
  CHECK((*running)->repeat_index == 1);
  CHECK(States(q) == std::vector<S>{S::kRunning, S::kPending, S::kPending});
  // Opening marks nothing; the daemon decides (it resumes the run).
  REQUIRE(q.Finish((*running)->id, S::kCompleted, "").ok());
  CHECK(q.NextPending().value()->repeat_index == 2);
}

TEST_CASE("run queue: a file that is not a queue is refused, never replaced", "[queue]") {
  TempDir dir;
  { std::ofstream(dir / kQueueFileName) << "not a database, but someone's file\n"; }
  auto q = RunQueue::Open(dir.path());
  REQUIRE_FALSE(q.ok());
  CHECK(q.error().message.find(dir / kQueueFileName) != std::string::npos);
  std::ifstream in(dir / kQueueFileName);
  std::string line;
  std::getline(in, line);
  CHECK(line == "not a database, but someone's file");

  // Another SQLite file (e.g. a run store put in the wrong place).
  TempDir other;
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open((other / kQueueFileName).c_str(), &db) == SQLITE_OK);
  REQUIRE(sqlite3_exec(db, "CREATE TABLE t(x); PRAGMA application_id=7", nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(db);
  auto r = RunQueue::Open(other.path());
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().message.find("not a standcal run queue") != std::string::npos);
}
