#include <grp.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "daemon_test_util.hpp"
#include "standcal/config/section.hpp"
#include "standcal/control/control_socket.hpp"
#include "test_skip.hpp"

using namespace standcal;
using namespace standcal::settings;
using namespace standcal::control;
using standcal::daemon::testing::TempDir;
using standcal::daemon::testing::WaitFor;

namespace {

std::string PrimaryGroupName() {
  group* g = getgrgid(getgid());
  return g ? g->gr_name : "";
}

ControlSocketOptions Options(const TempDir& dir) {
  ControlSocketOptions o;
  o.socket_path = dir / "control.sock";
  o.group = PrimaryGroupName();
  return o;
}

// A raw client connection, for sending bytes the CLI client never would.
class RawClient {
 public:
  explicit RawClient(const std::string& path) {
    fd_ = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
    connected_ = connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
    timeval tv{5, 0};  // a receive deadline, so a broken server fails the test instead of hanging
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~RawClient() { close(fd_); }
  bool connected() const { return connected_; }
  void Send(const std::string& bytes) {
    ssize_t n = send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    (void)n;
  }
  void ShutdownWrite() { shutdown(fd_, SHUT_WR); }
  // Reads until `lines` newlines arrived, EOF, or the receive timeout.
  std::vector<std::string> ReadLines(std::size_t lines) {
    std::string buf;
    char chunk[4096];
    while (static_cast<std::size_t>(std::count(buf.begin(), buf.end(), '\n')) < lines) {
      ssize_t n = recv(fd_, chunk, sizeof chunk, 0);
      if (n <= 0) break;
      buf.append(chunk, static_cast<std::size_t>(n));
    }
    std::vector<std::string> out;
    std::size_t start = 0, nl;
    while ((nl = buf.find('\n', start)) != std::string::npos) {
      out.push_back(buf.substr(start, nl - start));
      start = nl + 1;
    }
    return out;
  }
  // True when the server closed the connection (recv returns 0).
  bool ClosedByServer() {
    char c;
    return recv(fd_, &c, 1, 0) == 0;
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

bool Contains(const std::string& s, const std::string& needle) { return s.find(needle) != std::string::npos; }

}  // namespace

TEST_CASE("IsPeerAuthorised: root, the daemon's user, and group members only") {
  const uid_t daemon_uid = 990;
  const gid_t group = 991;
  PeerCredentials root{1, 0, 0, {}};
  PeerCredentials self{2, 990, 990, {}};
  PeerCredentials member_primary{3, 1000, 991, {}};
  PeerCredentials member_supplementary{4, 1000, 1000, {27, 991}};
  PeerCredentials stranger{5, 1000, 1000, {27, 100}};
  CHECK(IsPeerAuthorised(root, daemon_uid, group));
  CHECK(IsPeerAuthorised(self, daemon_uid, group));
  CHECK(IsPeerAuthorised(member_primary, daemon_uid, group));
  CHECK(IsPeerAuthorised(member_supplementary, daemon_uid, group));
  CHECK_FALSE(IsPeerAuthorised(stranger, daemon_uid, group));
  CHECK_FALSE(IsPeerAuthorised(member_supplementary, daemon_uid, std::nullopt));
}

TEST_CASE("CommandQueue is bounded, FIFO, and flags aborts") {
  CommandQueue q(2);
  CHECK_FALSE(q.TryPop().has_value());
  CHECK_FALSE(q.WaitPop(std::chrono::milliseconds(1)).has_value());
  ControlCommand pause;
  pause.kind = ControlCommandKind::kPause;
  ControlCommand abort;
  abort.kind = ControlCommandKind::kAbort;
  REQUIRE(q.Push(pause));
  CHECK_FALSE(q.abort_requested());
  REQUIRE(q.Push(abort));
  CHECK(q.abort_requested());
  CHECK_FALSE(q.Push(pause));  // full
  CHECK(q.TryPop()->kind == ControlCommandKind::kPause);
  CHECK(q.WaitPop(std::chrono::milliseconds(1))->kind == ControlCommandKind::kAbort);
  CHECK(q.abort_requested());  // until the run loop clears it
  q.ClearAbort();
  CHECK_FALSE(q.abort_requested());

  // WaitPop wakes for a command pushed from another thread.
  std::thread producer([&] { q.Push(pause); });
  std::optional<ControlCommand> got = q.WaitPop(std::chrono::seconds(5));
  producer.join();
  REQUIRE(got.has_value());
  CHECK(got->kind == ControlCommandKind::kPause);
}

TEST_CASE("HandleControlLine answers status and queues the rest") {
  StatusSnapshot s;
  s.phase = RunPhase::kPaused;
  CommandQueue q;
  PeerCredentials peer{77, 1000, 1000, {}};
  std::string reply = HandleControlLine("{\"cmd\":\"status\"}", s, q, peer, 4096);
  CHECK(Contains(reply, "\"phase\":\"paused\""));
  CHECK(q.size() == 0);
  reply = HandleControlLine("{\"cmd\":\"abort\",\"reason\":\"test\"}", s, q, peer, 4096);
  CHECK(Contains(reply, "\"queued\":true"));
  std::optional<ControlCommand> c = q.TryPop();
  REQUIRE(c.has_value());
  CHECK(c->kind == ControlCommandKind::kAbort);
  CHECK(c->reason == "test");
  CHECK(c->peer_uid == 1000);
  CHECK(c->peer_pid == 77);
  reply = HandleControlLine("garbage", s, q, peer, 4096);
  CHECK(Contains(reply, "\"ok\":false"));
}

TEST_CASE("ControlServer: status, commands, malformed and oversized requests over a real socket") {
  TempDir dir;
  StatusBoard board;
  board.Update([](StatusSnapshot& s) {
    s.run_id = "run-7";
    s.phase = RunPhase::kMeasuring;
    s.position = 4;
    s.positions_total = 18;
  });
  CommandQueue queue;
  ControlServer server(Options(dir), board, queue);
  Status started = server.Start();
  REQUIRE(started.ok());
  const std::string path = dir / "control.sock";

  struct stat st {};
  REQUIRE(lstat(path.c_str(), &st) == 0);
  CHECK(S_ISSOCK(st.st_mode));
  CHECK((st.st_mode & 0777) == 0660);
  CHECK(st.st_gid == getgid());

  Result<std::string> status = SendControlRequest(path, "{\"cmd\":\"status\"}");
  REQUIRE(status.ok());
  Result<FlatJsonObject> parsed = ParseFlatJsonObject(*status);
  REQUIRE(parsed.ok());
  CHECK(parsed->Find("run_id")->string == "run-7");
  CHECK(parsed->Find("phase")->string == "measuring");
  CHECK(parsed->Find("position")->number == 4);

  // The snapshot is read per request: updates show up.
  board.Update([](StatusSnapshot& s) { s.position = 5; });
  CHECK(Contains(*SendControlRequest(path, "{\"cmd\":\"status\"}"), "\"position\":5"));

  Result<std::string> paused = SendControlRequest(path, "{\"cmd\":\"pause\",\"reason\":\"coffee\"}");
  REQUIRE(paused.ok());
  CHECK(Contains(*paused, "\"queued\":true"));
  std::optional<ControlCommand> cmd = queue.WaitPop(std::chrono::seconds(5));
  REQUIRE(cmd.has_value());
  CHECK(cmd->kind == ControlCommandKind::kPause);
  CHECK(cmd->reason == "coffee");
  CHECK(cmd->peer_uid == geteuid());

  Result<std::string> bad = SendControlRequest(path, "{\"cmd\":\"status\"");
  REQUIRE(bad.ok());
  CHECK(Contains(*bad, "\"ok\":false"));
  CHECK(Contains(*bad, "malformed request"));

  {
    // Several lines on one connection: one reply each, in order; CRLF accepted.
    RawClient c(path);
    REQUIRE(c.connected());
    c.Send("{\"cmd\":\"status\"}\r\n{\"cmd\":\"nope\"}\n{\"cmd\":\"resume\"}\n");
    std::vector<std::string> lines = c.ReadLines(3);
    REQUIRE(lines.size() == 3);
    CHECK(Contains(lines[0], "\"cmd\":\"status\""));
    CHECK(Contains(lines[1], "unknown cmd 'nope'"));
    CHECK(Contains(lines[2], "\"cmd\":\"resume\""));
  }
  {
    // A request without a newline, then EOF: still answered.
    RawClient c(path);
    c.Send("{\"cmd\":\"report\"}");
    c.ShutdownWrite();
    std::vector<std::string> lines = c.ReadLines(1);
    REQUIRE(lines.size() == 1);
    CHECK(Contains(lines[0], "\"cmd\":\"report\""));
  }
  {
    // Over the limit without a newline: error reply, then the server hangs up.
    RawClient c(path);
    c.Send(std::string(5000, 'x'));
    std::vector<std::string> lines = c.ReadLines(1);
    REQUIRE(lines.size() == 1);
    CHECK(Contains(lines[0], "longer than 4096"));
    CHECK(c.ClosedByServer());
  }
  {
    RawClient c(path);
    c.Send(std::string("\0\xff\x01garbage\n", 11));
    std::vector<std::string> lines = c.ReadLines(1);
    REQUIRE(lines.size() == 1);
    CHECK(Contains(lines[0], "\"ok\":false"));
  }
  // Still alive after all that.
  CHECK(SendControlRequest(path, "{\"cmd\":\"status\"}").ok());
  CHECK(WaitFor([&] { return queue.size() == 2; }));  // resume, report
  ControlServer::Stats stats = server.stats();
  CHECK(stats.oversized == 1);
  CHECK(stats.malformed >= 3);

  server.Stop();
  CHECK_FALSE(std::filesystem::exists(path));
  Result<std::string> after = SendControlRequest(path, "{\"cmd\":\"status\"}");
  REQUIRE_FALSE(after.ok());
  CHECK(after.error().code == Error::Code::kNotConnected);
}

TEST_CASE("ControlServer: idle clients are closed, so they cannot hold slots forever") {
  TempDir dir;
  StatusBoard board;
  CommandQueue queue;
  ControlSocketOptions o = Options(dir);
  o.client_idle_timeout_ms = 200;
  o.max_clients = 1;
  ControlServer server(o, board, queue);
  REQUIRE(server.Start().ok());
  RawClient idle(o.socket_path);
  REQUIRE(idle.connected());
  // The idle one is dropped within timeout + one poll round.
  CHECK(idle.ClosedByServer());
  CHECK(SendControlRequest(o.socket_path, "{\"cmd\":\"status\"}").ok());
}

TEST_CASE("ControlServer: too many clients get a busy reply") {
  TempDir dir;
  StatusBoard board;
  CommandQueue queue;
  ControlSocketOptions o = Options(dir);
  o.max_clients = 1;
  ControlServer server(o, board, queue);
  REQUIRE(server.Start().ok());
  RawClient first(o.socket_path);
  first.Send("{\"cmd\":\"status\"}\n");
  REQUIRE(first.ReadLines(1).size() == 1);  // `first` is registered and still open
  Result<std::string> second = SendControlRequest(o.socket_path, "{\"cmd\":\"status\"}");
  REQUIRE(second.ok());
  CHECK(Contains(*second, "busy"));
  CHECK(server.stats().refused_busy == 1);
}

TEST_CASE("ControlServer: stale sockets are replaced - other files and live daemons are not") {
  TempDir dir;
  StatusBoard board;
  CommandQueue queue;
  ControlSocketOptions o = Options(dir);
  {
    // A socket file nobody listens on, as a crashed daemon leaves it.
    int fd = socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, o.socket_path.c_str(), sizeof(addr.sun_path) - 1);
    REQUIRE(bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0);
    close(fd);
  }
  ControlServer first(o, board, queue);
  REQUIRE(first.Start().ok());
  CHECK(SendControlRequest(o.socket_path, "{\"cmd\":\"status\"}").ok());

  ControlServer second(o, board, queue);
  Status refused = second.Start();
  REQUIRE_FALSE(refused.ok());
  CHECK(Contains(refused.error().message, "another process is listening"));
  CHECK(SendControlRequest(o.socket_path, "{\"cmd\":\"status\"}").ok());  // first unaffected
  first.Stop();

  {
    std::ofstream f(o.socket_path);
    f << "precious";
  }
  ControlServer third(o, board, queue);
  Status not_socket = third.Start();
  REQUIRE_FALSE(not_socket.ok());
  CHECK(Contains(not_socket.error().message, "not a socket"));
  std::ifstream f(o.socket_path);
  std::string content;
  f >> content;
  CHECK(content == "precious");
}

TEST_CASE("ControlServer: unknown group and bad options fail Start with a message") {
  TempDir dir;
  StatusBoard board;
  CommandQueue queue;
  ControlSocketOptions o = Options(dir);
  o.group = "no-such-group-standcal-test";
  ControlServer server(o, board, queue);
  Status s = server.Start();
  REQUIRE_FALSE(s.ok());
  CHECK(Contains(s.error().message, "does not exist"));
  o.group = "";
  o.socket_path = "relative.sock";
  CHECK_FALSE(ControlServer(o, board, queue).Start().ok());
}

TEST_CASE("ControlServer: peer credentials are checked even if the socket file is open to all") {
  if (geteuid() != 0) standcal::testing::SkipTest("not root: cannot connect as another user");
  TempDir dir;
  StatusBoard board;
  CommandQueue queue;
  ControlSocketOptions o = Options(dir);  // group: root's primary group
  ControlServer server(o, board, queue);
  REQUIRE(server.Start().ok());
  // Simulate a mis-set mode: the file check alone would now admit anyone.
  REQUIRE(chmod(o.socket_path.c_str(), 0666) == 0);
  REQUIRE(chmod(dir.path().c_str(), 0755) == 0);

  int pipe_fds[2];
  REQUIRE(pipe(pipe_fds) == 0);
  pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    // nobody:nogroup, no supplementary groups.
    close(pipe_fds[0]);
    if (setgroups(0, nullptr) != 0 || setgid(65534) != 0 || setuid(65534) != 0) _exit(2);
    int fd = socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, o.socket_path.c_str(), sizeof(addr.sun_path) - 1);
    if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) _exit(3);
    const char req[] = "{\"cmd\":\"abort\"}\n";
    (void)!send(fd, req, sizeof req - 1, MSG_NOSIGNAL);  // the server may have hung up already
    char buf[512];
    ssize_t n = read(fd, buf, sizeof buf);
    if (n > 0) (void)!write(pipe_fds[1], buf, static_cast<std::size_t>(n));
    _exit(0);
  }
  close(pipe_fds[1]);
  std::string reply;
  char buf[512];
  ssize_t n;
  while ((n = read(pipe_fds[0], buf, sizeof buf)) > 0) reply.append(buf, static_cast<std::size_t>(n));
  close(pipe_fds[0]);
  int wstatus = 0;
  waitpid(child, &wstatus, 0);
  REQUIRE(WIFEXITED(wstatus));
  REQUIRE(WEXITSTATUS(wstatus) == 0);
  CHECK(Contains(reply, "permission denied"));
  CHECK(queue.size() == 0);  // the abort was not queued
  CHECK_FALSE(queue.abort_requested());
  CHECK(server.stats().rejected_peers == 1);
}

TEST_CASE("ControlSocketOptions from YAML") {
  auto root = config::Section::LoadString(
      "control:\n  socket_path: /run/x/c.sock\n  group: operators\n  max_request_bytes: 1024\n");
  ControlSocketOptions o = ControlSocketOptions::FromYaml(root.Child("control"));
  CHECK(o.socket_path == "/run/x/c.sock");
  CHECK(o.group == "operators");
  CHECK(o.max_request_bytes == 1024);
  auto bad = config::Section::LoadString("control:\n  socket_path: relative\n");
  CHECK_THROWS_AS(ControlSocketOptions::FromYaml(bad.Child("control")), config::ConfigError);
}
