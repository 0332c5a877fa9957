// The queue requests of the control socket (queue_requests.hpp) over a real
// Unix socket: a ControlServer with the daemon's handler and a real queue file.
#include <grp.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <fstream>

#include "daemon_test_util.hpp"
#include "standcal/control/control_socket.hpp"
#include "standcal/service/queue_requests.hpp"

using namespace standcal;
using namespace standcal::settings;
using namespace standcal::store;
using namespace standcal::control;
using namespace standcal::service;
using standcal::daemon::testing::TempDir;

namespace {

bool Contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

struct Daemon {
  TempDir dir;
  LockedRunQueue queue{RunQueue::Open(dir.path()).value()};
  StatusBoard board;
  CommandQueue commands;
  QueueRequestHandler handler{queue, commands};
  std::unique_ptr<ControlServer> server;
  std::string socket = dir / "control.sock";

  Daemon() {
    ControlSocketOptions o;
    o.socket_path = socket;
    group* g = getgrgid(getgid());
    o.group = g ? g->gr_name : "";
    server = std::make_unique<ControlServer>(o, board, commands, &handler);
    REQUIRE(server->Start().ok());
  }
  std::string Ask(const std::string& line) {
    auto r = SendControlRequest(socket, line);
    REQUIRE(r.ok());
    return r.value();
  }
  FlatJsonObject AskJson(const std::string& line) {
    auto parsed = ParseFlatJsonObject(Ask(line), 1 << 20);
    REQUIRE(parsed.ok());
    return parsed.value();
  }
  QueueListing List() {
    auto l = ParseQueueReply(AskJson("{\"cmd\":\"queue\"}"));
    REQUIRE(l.ok());
    return l.value();
  }
};

const std::string kDemo = std::string(STANDCAL_SHIPPED_CONFIG_DIR) + "/demo.yaml";

std::string Submit(const std::string& path, int repeat) {
  return FlatJsonWriter().Add("cmd", "submit").Add("config", path).Add("repeat", repeat).str();
}

}  // namespace

TEST_CASE("queue requests over the socket: submit, list, cancel, pause and resume the queue", "[queue]") {
  Daemon d;
  const FlatJsonObject submitted = d.AskJson(Submit(kDemo, 3));
  CHECK(Contains(d.Ask(Submit(kDemo, 1)), "\"first_id\":4"));  // a fourth item
  CHECK(submitted.Find("ok")->boolean);
  CHECK(submitted.Find("first_id")->number == 1);
  CHECK(submitted.Find("last_id")->number == 3);

  QueueListing l = d.List();
  REQUIRE(l.items.size() == 4);
  CHECK(l.pending == 4);
  CHECK(l.items[0].config_path == kDemo);
  CHECK(l.items[2].repeat_index == 3);
  CHECK(l.items[2].repeat_total == 3);
  CHECK(l.items[3].repeat_total == 1);
  CHECK_FALSE(l.flags.paused);

  // A pending item is cancelled at once.
  const FlatJsonObject cancelled = d.AskJson("{\"cmd\":\"cancel\",\"id\":2}");
  CHECK(cancelled.Find("ok")->boolean);
  CHECK(cancelled.Find("now")->string == "cancelled");
  CHECK(d.List().items[1].state == QueueItemState::kCancelled);
  CHECK(Contains(d.Ask("{\"cmd\":\"cancel\",\"id\":2}"), "already ended (cancelled)"));
  CHECK(Contains(d.Ask("{\"cmd\":\"cancel\",\"id\":77}"), "no queue item 77"));
  CHECK_FALSE(d.commands.abort_requested());

  // Idle: the run commands are refused with the reason, not left for a later run.
  for (const char* cmd : {"pause", "resume", "abort", "report"}) {
    const std::string reply = d.Ask(std::string("{\"cmd\":\"") + cmd + "\"}");
    INFO(reply);
    CHECK(Contains(reply, "\"ok\":false"));
    CHECK(Contains(reply, "no run in progress"));
  }
  CHECK(d.commands.size() == 0);
  CHECK(Contains(d.Ask("{\"cmd\":\"status\"}"), "\"ok\":true"));

  // The running item: its run gets pause as before, and cancel aborts it with the reason "cancelled".
  REQUIRE(d.queue.With([](RunQueue& q) { return q.Start(1); }).ok());
  CHECK(Contains(d.Ask("{\"cmd\":\"pause\"}"), "\"queued\":true"));
  CHECK(d.commands.TryPop()->kind == ControlCommandKind::kPause);
  const FlatJsonObject aborting = d.AskJson("{\"cmd\":\"cancel\",\"id\":1}");
  CHECK(aborting.Find("now")->string == "aborting");
  CHECK(d.commands.abort_requested());
  CHECK(d.commands.abort_reason() == "cancelled");
  CHECK(d.List().items[0].state == QueueItemState::kRunning);  // until its run has stopped

  // Pausing the queue is recorded with its reason.
  CHECK(Contains(d.Ask("{\"cmd\":\"queue_pause\",\"reason\":\"bench maintenance\"}"), "\"paused\":true"));
  l = d.List();
  CHECK(l.flags.paused);
  CHECK(l.flags.pause_reason == "bench maintenance");
  CHECK(Contains(d.Ask("{\"cmd\":\"queue_resume\"}"), "\"paused\":false"));
  CHECK_FALSE(d.List().flags.paused);
}

TEST_CASE("queue requests: a configuration that does not load is refused with the loader's message", "[queue]") {
  Daemon d;
  const std::string bad = d.dir / "bad.yaml";
  {
    std::ifstream in(kDemo);
    std::ofstream out(bad);
    out << in.rdbuf() << "\nqueue:\n  stop_on_failures: true\n";
  }
  const std::string reply = d.Ask(Submit(bad, 2));
  INFO(reply);
  CHECK(Contains(reply, "\"ok\":false"));
  CHECK(Contains(reply, "submit refused: configuration error"));
  CHECK(Contains(reply, bad));                 // the file
  CHECK(Contains(reply, "stop_on_failures"));  // the key
  CHECK(Contains(reply, "allowed here"));      // what is allowed
  CHECK(Contains(reply, "run_at_start"));
  const std::string missing = d.Ask(Submit(d.dir / "missing.yaml", 1));
  CHECK(Contains(missing, "\"ok\":false"));
  CHECK(Contains(missing, "missing.yaml"));
  CHECK(d.List().items.empty());  // nothing was queued
}

TEST_CASE("queue requests: what the parser refuses, and a run without a queue says so", "[queue]") {
  auto error = [](const std::string& line) {
    auto r = ParseControlRequest(line);
    return r.ok() ? std::string() : r.error().message;
  };
  CHECK(Contains(error("{\"cmd\":\"submit\"}"), "submit needs \"config\""));
  CHECK(Contains(error("{\"cmd\":\"submit\",\"config\":\"relative.yaml\"}"), "absolute path"));
  CHECK(Contains(error("{\"cmd\":\"submit\",\"config\":\"/a.yaml\",\"repeat\":0}"), "[1, 100]"));
  CHECK(Contains(error("{\"cmd\":\"submit\",\"config\":\"/a.yaml\",\"repeat\":101}"), "[1, 100]"));
  CHECK(Contains(error("{\"cmd\":\"submit\",\"config\":\"/a.yaml\",\"repeat\":1.5}"), "[1, 100]"));
  CHECK(Contains(error("{\"cmd\":\"cancel\"}"), "cancel needs \"id\""));
  CHECK(Contains(error("{\"cmd\":\"cancel\",\"id\":0}"), "\"id\" must be an integer >= 1"));
  CHECK(Contains(error("{\"cmd\":\"status\",\"id\":3}"), "only accepted with cancel"));
  CHECK(Contains(error("{\"cmd\":\"queue\",\"repeat\":3}"), "only accepted with submit"));
  auto ok = ParseControlRequest("{\"cmd\":\"submit\",\"config\":\"/a.yaml\",\"repeat\":100}");
  REQUIRE(ok.ok());
  CHECK(ok->kind == ControlCommandKind::kSubmit);
  CHECK(ok->repeat == 100);
  CHECK(ok->config_path == "/a.yaml");
  auto cancel = ParseControlRequest("{\"cmd\":\"cancel\",\"id\":12}");
  REQUIRE(cancel.ok());
  CHECK(cancel->item_id == 12);
  CHECK(ParseControlRequest("{\"cmd\":\"queue_pause\",\"reason\":\"r\"}").ok());

  // A foreground run's socket (no handler): queue requests are refused with the reason.
  CommandQueue commands;
  const std::string reply =
      HandleControlLine("{\"cmd\":\"queue\"}", StatusSnapshot{}, commands, PeerCredentials{}, 4096);
  CHECK(Contains(reply, "no run queue here"));
  CHECK(commands.size() == 0);
}

TEST_CASE("queue reply: a long queue lists the earliest pending and the latest finished, with the counts left out",
          "[queue]") {
  std::vector<QueueItem> items;
  for (int i = 1; i <= 200; ++i) {
    QueueItem q;
    q.id = i;
    q.config_path = "/etc/standcal/a-rather-long-configuration-name-for-a-bench.yaml";
    q.state = i <= 100 ? QueueItemState::kCompleted : i == 101 ? QueueItemState::kRunning : QueueItemState::kPending;
    q.run_id = "20261216T120000Z-abcd";
    items.push_back(q);
  }
  const std::string reply = FormatQueueReply(items, QueueFlags{});
  CHECK(reply.size() < 60000);  // the client reads at most 64 KiB
  auto parsed = ParseFlatJsonObject(reply, 1 << 20);
  REQUIRE(parsed.ok());
  auto l = ParseQueueReply(parsed.value());
  REQUIRE(l.ok());
  CHECK(l->pending == 99);
  CHECK(l->finished_omitted == 100 - kQueueListMaxFinished);
  CHECK(l->pending_omitted == 99 - kQueueListMaxPending);
  REQUIRE(l->items.size() == size_t(kQueueListMaxFinished + 1 + kQueueListMaxPending));
  CHECK(l->items.front().id == 100 - kQueueListMaxFinished + 1);
  CHECK(l->items[kQueueListMaxFinished].state == QueueItemState::kRunning);
  CHECK(l->items.back().id == 101 + kQueueListMaxPending);
}
