// `standcal daemon`'s run queue with the real binary: submissions over the
// control socket and the CLI, runs completing unattended, SIGKILL and
// restart, failure policies. Most runs use the fake backend (a whole run in
// well under a second); the run killed mid-way uses the simulator, so there is
// time to kill it.
#include <sys/wait.h>
#include <catch2/catch.hpp>

#include <map>
#include <set>

#include "e2e_util.hpp"
#include "standcal/control/control_socket.hpp"
#include "standcal/service/queue_requests.hpp"
#include "standcal/store/run_queue.hpp"
#include "standcal/store/run_store.hpp"

using namespace e2e;
using namespace standcal::store;
using namespace standcal::control;
using namespace standcal::service;

namespace {

// A configuration in its own directory `dir/name/config.yaml`.
fs::path Config(const fs::path& dir, const std::string& name, const std::function<void(YAML::Node&)>& edit = {}) {
  const fs::path sub = dir / name;
  fs::create_directories(sub);
  return WriteConfig(sub, [&](YAML::Node& c) {
    c["hardware"]["backend"] = "fake";
    c["control"]["group"] = "";  // the unit's group exists on a lab PC, not here
    if (edit) edit(c);
  });
}

// Every position fails its checks at once: the run fails after the first.
void Failing(YAML::Node& c) {
  c["checks"]["accel_spread_min"] = 0.0;
  c["checks"]["accel_spread_max"] = 1e-12;
  c["run"]["max_attempts"] = 1;
  c["run"]["max_consecutive_failed"] = 1;
}

// One request to the daemon; its parsed reply.
std::optional<FlatJsonObject> Ask(const fs::path& socket, const char* request) {
  auto reply = SendControlRequest(socket.string(), request, std::chrono::milliseconds(2000));
  if (!reply.ok()) return std::nullopt;
  auto parsed = ParseFlatJsonObject(reply.value(), 1 << 20);
  if (!parsed.ok()) return std::nullopt;
  return parsed.value();
}
std::optional<FlatJsonObject> Status(const fs::path& socket) { return Ask(socket, "{\"cmd\":\"status\"}"); }
std::optional<QueueListing> Listing(const fs::path& socket) {
  auto reply = Ask(socket, "{\"cmd\":\"queue\"}");
  if (!reply) return std::nullopt;
  auto l = ParseQueueReply(*reply);
  if (!l.ok()) return std::nullopt;
  return l.value();
}

int CountState(const QueueListing& l, QueueItemState s) {
  return int(std::count_if(l.items.begin(), l.items.end(), [&](const QueueItem& q) { return q.state == s; }));
}

int Cli(const std::string& args, const fs::path& out) {
  const std::string cmd = std::string(STANDCAL_BINARY) + " " + args + " > " + out.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::vector<QueueItem> Items(const fs::path& data) {
  auto q = RunQueue::Open(data.string());
  REQUIRE(q.ok());
  return q->List().value();
}

RunState StoredState(const fs::path& data, const std::string& run_id) {
  auto store = RunStore::Open((data / run_id).string(), RunStore::Mode::kReadOnly);
  REQUIRE(store.ok());
  return store->Metadata()->state;
}

// A daemon's directory with two configurations: `fast` (fake backend, the
// daemon's own: idle at start) and `slow` (the simulator at 100× real time:
// seconds per run, time to act while it runs).
struct Bench {
  fs::path dir, data, socket, fast, slow;
  explicit Bench(const std::string& name) : dir(TempDir(name)), data(dir / "data"), socket(dir / "control.sock") {
    fast = Config(dir, "fast", [](YAML::Node& c) { c["queue"]["run_at_start"] = false; });
    slow = Config(dir, "slow", [](YAML::Node& c) { c["hardware"]["backend"] = "simulated"; });
  }
  std::vector<std::string> Args(const fs::path& config) const {
    return {"daemon", "--config", config.string(), "--data-dir", data.string(), "--socket", socket.string()};
  }
  // The daemon on `config` started again with --once (exit when nothing is
  // pending, with the last run's code), to its exit; its exit code.
  int RunOnce(const fs::path& config) const {
    std::vector<std::string> a = Args(config);
    a.insert(a.begin() + 1, "--once");
    const int code = WaitExit(Spawn(a, dir / "log2"), 180);
    UNSCOPED_INFO(ReadFile(dir / "log2"));
    return code;
  }
  // The daemon on `fast`, idle and answering.
  pid_t StartIdle() const {
    const pid_t pid = Spawn(Args(fast), dir / "log");
    REQUIRE(WaitFor([&] { return Listing(socket).has_value(); }, 60));
    return pid;
  }
};

}  // namespace

TEST_CASE("queue: three runs submitted to an idle daemon complete unattended, standcal queue lists them with run ids",
          "[e2e][queue]") {
  const fs::path dir = TempDir("queue");
  const fs::path data = dir / "data", socket = dir / "control.sock";
  const fs::path daemon_config = Config(dir, "daemon", [](YAML::Node& c) { c["queue"]["run_at_start"] = false; });
  const fs::path run_config = Config(dir, "run");
  const pid_t pid =
      Spawn({"daemon", "--config", daemon_config.string(), "--data-dir", data.string(), "--socket", socket.string()},
            dir / "log");
  // queue.run_at_start: false — idle, nothing queued.
  REQUIRE(WaitFor([&] { return Listing(socket).has_value(); }, 60));
  CHECK(Listing(socket)->items.empty());
  CHECK(Status(socket)->Find("phase")->string == "idle");
  const fs::path out = dir / "out.txt";
  REQUIRE(Cli("status --socket " + socket.string(), out) == 0);
  CHECK(ReadFile(out).find("idle: no run in progress") != std::string::npos);
  CHECK(Cli("pause --socket " + socket.string(), out) == 1);  // nothing to pause
  CHECK(ReadFile(out).find("no run in progress") != std::string::npos);

  REQUIRE(Cli("submit --config " + run_config.string() + " --repeat 3 --socket " + socket.string(), out) == 0);
  CHECK(ReadFile(out).find("items 1 to 3") != std::string::npos);
  INFO(ReadFile(dir / "log"));
  REQUIRE(WaitFor(
      [&] {
        auto l = Listing(socket);
        return l && CountState(*l, QueueItemState::kCompleted) == 3;
      },
      120));
  const QueueListing l = *Listing(socket);
  std::set<std::string> run_ids;
  for (const QueueItem& q : l.items) {
    CHECK(q.config_path == run_config.string());
    CHECK(StoredState(data, q.run_id) == RunState::kCompleted);
    run_ids.insert(q.run_id);
  }
  CHECK(run_ids.size() == 3);
  CHECK(l.items[2].repeat_index == 3);
  // The CLI's listing: every item completed, with its run id.
  REQUIRE(Cli("queue --socket " + socket.string(), out) == 0);
  const std::string listing = ReadFile(out);
  INFO(listing);
  CHECK(listing.find("0 running, 0 pending") != std::string::npos);
  for (const std::string& id : run_ids) CHECK(listing.find(id) != std::string::npos);
  size_t completed = 0;
  for (size_t at = listing.find("completed"); at != std::string::npos; at = listing.find("completed", at + 1))
    ++completed;
  CHECK(completed == 3);

  // A configuration that does not load is refused, naming file and key; nothing is queued.
  const fs::path bad = Config(dir, "bad", [](YAML::Node& c) { c["queue"]["stop_on_failures"] = true; });
  CHECK(Cli("submit --config " + bad.string() + " --socket " + socket.string(), out) == 1);
  CHECK(ReadFile(out).find(bad.string()) != std::string::npos);
  CHECK(ReadFile(out).find("stop_on_failures") != std::string::npos);
  // A paused queue starts nothing; a pending item cancelled never runs.
  REQUIRE(Cli("queue pause --socket " + socket.string(), out) == 0);
  REQUIRE(Cli("submit --config " + run_config.string() + " --socket " + socket.string(), out) == 0);
  CHECK(ReadFile(out).find("item 4") != std::string::npos);
  REQUIRE(Cli("cancel 4 --socket " + socket.string(), out) == 0);
  REQUIRE(Cli("queue resume --socket " + socket.string(), out) == 0);
  auto after = Listing(socket);
  REQUIRE(after);
  CHECK(after->items.size() == 4);
  CHECK(after->items[3].state == QueueItemState::kCancelled);
  CHECK(after->items[3].run_id.empty());
  // Bad arguments: exit 2 with the reason.
  CHECK(Cli("submit --config " + run_config.string() + " --repeat 0 --socket " + socket.string(), out) == 2);
  CHECK(ReadFile(out).find("--repeat") != std::string::npos);
  CHECK(Cli("cancel first --socket " + socket.string(), out) == 2);
  CHECK(Cli("queue frobnicate --socket " + socket.string(), out) == 2);
  CHECK(ReadFile(out).find("pause or resume") != std::string::npos);

  kill(pid, SIGTERM);
  CHECK(WaitExit(pid, 60) == 0);
  CHECK(Items(data).size() == 4);  // the queue is on disk
  fs::remove_all(dir);
}

TEST_CASE(
    "queue: SIGKILL during the second run, after a restart it completes without re-measuring, then the third runs",
    "[e2e][queue]") {
  const Bench b("queue-kill");
  const fs::path &dir = b.dir, &data = b.data, &socket = b.socket, &fast = b.fast, &slow = b.slow;
  const pid_t pid = b.StartIdle();
  for (const fs::path& c : {fast, slow, fast}) {
    auto r = SendControlRequest(socket.string(), FlatJsonWriter().Add("cmd", "submit").Add("config", c.string()).str());
    REQUIRE(r.ok());
    REQUIRE(r->find("\"ok\":true") != std::string::npos);
  }
  INFO(ReadFile(dir / "log"));
  // The second run has stored a few positions.
  REQUIRE(WaitFor(
      [&] {
        auto l = Listing(socket);
        auto s = Status(socket);
        return l && s && l->items.size() == 3 && l->items[1].state == QueueItemState::kRunning &&
               !l->items[1].run_id.empty() && s->Find("positions_done")->number >= 3;
      },
      120));
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);

  std::vector<QueueItem> items = Items(data);
  REQUIRE(items.size() == 3);
  CHECK(items[0].state == QueueItemState::kCompleted);
  CHECK(items[1].state == QueueItemState::kRunning);
  CHECK(items[2].state == QueueItemState::kPending);
  const std::string run2 = items[1].run_id;
  std::map<int, std::vector<std::string>> before;  // index → finished_utc of each stored attempt
  size_t planned = 0;
  {
    auto store = RunStore::Open((data / run2).string(), RunStore::Mode::kReadOnly);
    REQUIRE(store.ok());
    for (const MeasuredPosition& m : store->CompletedPositions().value()) before[m.index] = {};
    for (const MeasuredPosition& m : store->MeasuredPositions().value())
      if (before.count(m.index)) before[m.index].push_back(m.finished_utc);
    planned = store->Plan()->size();
  }
  REQUIRE(before.size() >= 3);
  REQUIRE(before.size() < planned);

  // Restarted (--once: exit when nothing is pending, with the last run's code).
  REQUIRE(b.RunOnce(fast) == 0);
  items = Items(data);
  REQUIRE(items.size() == 3);
  for (const QueueItem& q : items) CHECK(q.state == QueueItemState::kCompleted);
  CHECK(items[1].run_id == run2);  // the same run, continued
  CHECK(items[2].run_id != run2);
  CHECK(StoredState(data, items[2].run_id) == RunState::kCompleted);
  auto store = RunStore::Open((data / run2).string(), RunStore::Mode::kReadOnly);
  REQUIRE(store.ok());
  CHECK(store->Metadata()->state == RunState::kCompleted);
  CHECK(store->CompletedPositions()->size() == planned);
  std::map<int, std::vector<std::string>> after;
  for (const MeasuredPosition& m : store->MeasuredPositions().value())
    if (before.count(m.index)) after[m.index].push_back(m.finished_utc);
  CHECK(after == before);  // nothing stored before the kill was measured again
  int run_dirs = 0;
  for (const auto& e : fs::directory_iterator(data)) run_dirs += fs::exists(e.path() / "run.sqlite");
  CHECK(run_dirs == 3);
  fs::remove_all(dir);
}

TEST_CASE("queue: a failed run does not block the next, with queue.stop_on_failure the queue pauses with the reason",
          "[e2e][queue]") {
  const fs::path dir = TempDir("queue-fail");
  const fs::path failing = Config(dir, "failing", Failing);
  const fs::path good = Config(dir, "good");
  for (const bool stop_on_failure : {false, true}) {
    DYNAMIC_SECTION("stop_on_failure: " << stop_on_failure) {
      const fs::path data = dir / (stop_on_failure ? "data-stop" : "data-go");
      const fs::path daemon_config = Config(dir, stop_on_failure ? "daemon-stop" : "daemon-go", [&](YAML::Node& c) {
        c["queue"]["run_at_start"] = false;
        c["queue"]["stop_on_failure"] = stop_on_failure;
      });
      {
        auto q = RunQueue::Open(data.string());
        REQUIRE(q.ok());
        REQUIRE(q->Submit(failing.string(), 1).ok());
        REQUIRE(q->Submit(good.string(), 1).ok());
      }
      const pid_t pid = Spawn({"daemon", "--once", "--config", daemon_config.string(), "--data-dir", data.string(),
                               "--socket", (dir / "control.sock").string()},
                              dir / "log");
      const int code = WaitExit(pid, 120);
      INFO(ReadFile(dir / "log"));
      const std::vector<QueueItem> items = Items(data);
      REQUIRE(items.size() == 2);
      CHECK(items[0].state == QueueItemState::kFailed);
      CHECK(!items[0].run_id.empty());
      CHECK(items[0].reason.find("max_consecutive_failed") != std::string::npos);
      auto q = RunQueue::Open(data.string());
      REQUIRE(q.ok());
      if (!stop_on_failure) {
        CHECK(code == 0);  // the last run's code
        CHECK(items[1].state == QueueItemState::kCompleted);
        CHECK_FALSE(q->Flags()->paused);
      } else {
        CHECK(code == 1);
        CHECK(items[1].state == QueueItemState::kPending);
        CHECK(q->Flags()->paused);
        CHECK(q->Flags()->pause_reason.find("stop_on_failure") != std::string::npos);
      }
    }
  }
  fs::remove_all(dir);
}

TEST_CASE("queue: SIGTERM stops the running item safely, it stays running and the next start finishes it",
          "[e2e][queue]") {
  const Bench b("queue-term");
  const fs::path &dir = b.dir, &data = b.data, &socket = b.socket, &slow = b.slow;
  // run_at_start: the daemon's own file is the slow run, submitted at start (the old one-run behaviour).
  const pid_t pid = Spawn(b.Args(slow), dir / "log");
  INFO(ReadFile(dir / "log"));
  REQUIRE(WaitFor(
      [&] {
        auto s = Status(socket);
        return s && s->Find("positions_done")->number >= 2;
      },
      120));
  kill(pid, SIGTERM);
  CHECK(WaitExit(pid, 60) == 1);  // it interrupted a run
  std::vector<QueueItem> items = Items(data);
  REQUIRE(items.size() == 1);
  CHECK(items[0].state == QueueItemState::kRunning);
  CHECK(items[0].config_path == slow.string());
  const std::string run_id = items[0].run_id;
  CHECK(StoredState(data, run_id) == RunState::kRunning);  // resumable

  // Started again (with a queue that is not empty: nothing new is submitted).
  REQUIRE(b.RunOnce(slow) == 0);
  items = Items(data);
  REQUIRE(items.size() == 1);
  CHECK(items[0].state == QueueItemState::kCompleted);
  CHECK(items[0].run_id == run_id);
  CHECK(StoredState(data, run_id) == RunState::kCompleted);
  fs::remove_all(dir);
}

TEST_CASE("queue: cancel of the running item aborts its run with the reason cancelled, the next item runs",
          "[e2e][queue]") {
  const Bench b("queue-cancel");
  const fs::path &dir = b.dir, &data = b.data, &socket = b.socket, &fast = b.fast, &slow = b.slow;
  const pid_t pid = b.StartIdle();
  const fs::path out = dir / "out.txt";
  REQUIRE(Cli("submit --config " + slow.string() + " --socket " + socket.string(), out) == 0);
  REQUIRE(Cli("submit --config " + fast.string() + " --socket " + socket.string(), out) == 0);
  INFO(ReadFile(dir / "log"));
  REQUIRE(WaitFor(
      [&] {
        auto s = Status(socket);
        return s && s->Find("positions_done")->number >= 1;
      },
      120));
  REQUIRE(Cli("cancel 1 --socket " + socket.string(), out) == 0);
  CHECK(ReadFile(out).find("its run is being aborted") != std::string::npos);
  REQUIRE(WaitFor(
      [&] {
        auto l = Listing(socket);
        return l && l->items.size() == 2 && l->items[1].state == QueueItemState::kCompleted;
      },
      120));
  const QueueListing l = *Listing(socket);
  CHECK(l.items[0].state == QueueItemState::kAborted);
  CHECK(l.items[0].reason.find("cancelled") != std::string::npos);
  CHECK(StoredState(data, l.items[0].run_id) == RunState::kAborted);
  kill(pid, SIGTERM);
  CHECK(WaitExit(pid, 60) == 0);
  fs::remove_all(dir);
}
