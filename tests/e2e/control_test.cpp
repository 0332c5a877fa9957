// The control socket and the systemd notification protocol, end to end.
#include <sys/socket.h>
#include <sys/un.h>
#include <catch2/catch.hpp>

#include <cstring>

#include "e2e_util.hpp"
#include "standcal/control/control_protocol.hpp"
#include "standcal/control/control_socket.hpp"
#include "standcal/store/run_store.hpp"

using namespace e2e;
using namespace standcal::store;
using namespace standcal::control;

namespace {

std::optional<FlatJsonObject> Status(const fs::path& socket) {
  auto reply = SendControlRequest(socket.string(), "{\"cmd\":\"status\"}", std::chrono::milliseconds(2000));
  if (!reply.ok()) return std::nullopt;
  auto parsed = ParseFlatJsonObject(reply.value(), 1 << 20);
  if (!parsed.ok()) return std::nullopt;
  return parsed.value();
}

std::string Phase(const fs::path& socket) {
  auto s = Status(socket);
  if (!s) return "";
  const JsonValue* p = s->Find("phase");
  return p ? p->string : "";
}

}  // namespace

TEST_CASE("status, pause, resume and abort over the control socket", "[e2e]") {
  const fs::path dir = TempDir("control");
  const fs::path config = WriteConfig(dir, [](YAML::Node& c) { c["hardware"]["simulator"]["time_scale"] = 20; });
  const fs::path data = dir / "data";
  const pid_t pid = Spawn({"run", "--config", config.string(), "--data-dir", data.string()}, dir / "log");
  const fs::path socket = data / "control.sock";
  REQUIRE(WaitFor([&] { return Phase(socket) == "measuring"; }, 120));
  auto s = Status(socket);
  REQUIRE(s);
  CHECK(s->Find("positions_total")->number > 10);
  CHECK(!s->Find("run_id")->string.empty());
  // The CLI's view of the same.
  const std::string out = (dir / "status.txt").string();
  CHECK(std::system((std::string(STANDCAL_BINARY) + " status --data-dir " + data.string() + " > " + out).c_str()) == 0);
  CHECK(ReadFile(out).find("position") != std::string::npos);
  CHECK(std::system(
            (std::string(STANDCAL_BINARY) + " status --json --data-dir " + data.string() + " > " + out).c_str()) == 0);
  CHECK(ReadFile(out).find("\"positions_total\"") != std::string::npos);

  CHECK(std::system((std::string(STANDCAL_BINARY) + " pause --data-dir " + data.string() + " > /dev/null").c_str()) ==
        0);
  REQUIRE(WaitFor([&] { return Phase(socket) == "paused"; }, 60));
  const double done_at_pause = Status(socket)->Find("positions_done")->number;
  CHECK(Phase(socket) == "paused");
  CHECK(Status(socket)->Find("positions_done")->number == done_at_pause);
  {
    auto store = RunStore::Open(RunDir(data).string(), RunStore::Mode::kReadOnly);
    CHECK(store->Metadata()->state == RunState::kPaused);
  }
  CHECK(std::system((std::string(STANDCAL_BINARY) + " resume --data-dir " + data.string() + " > /dev/null").c_str()) ==
        0);
  REQUIRE(
      WaitFor([&] { return Status(socket) && Status(socket)->Find("positions_done")->number > done_at_pause; }, 60));

  CHECK(std::system((std::string(STANDCAL_BINARY) + " abort --reason test --data-dir " + data.string() + " > /dev/null")
                        .c_str()) == 0);
  const int code = WaitExit(pid, 60);
  INFO(ReadFile(dir / "log"));
  CHECK(code == 1);
  auto store = RunStore::Open(RunDir(data).string(), RunStore::Mode::kReadOnly);
  REQUIRE(store.ok());
  CHECK(store->Metadata()->state == RunState::kAborted);
  CHECK(store->IntegrityCheck().ok());
  fs::remove_all(dir);
}

// standcal@.service gives each bench its own socket with --socket.
TEST_CASE(
    "a socket given with --socket: the daemon listens where the command line says, and control replies name the run",
    "[e2e]") {
  const fs::path dir = TempDir("socket");
  const fs::path config = WriteConfig(dir, [](YAML::Node& c) {
    c["hardware"]["simulator"]["time_scale"] = 20;
    c["control"]["group"] = "";  // the unit's group exists on a lab PC, not here
  });
  const fs::path socket = dir / "bench1.sock";
  const pid_t pid = Spawn({"daemon", "--once", "--config", config.string(), "--data-dir", (dir / "data").string(),
                           "--socket", socket.string()},
                          dir / "log");
  REQUIRE(WaitFor([&] { return Phase(socket) == "measuring"; }, 120));
  CHECK(!fs::exists(dir / "data" / "control.sock"));
  const std::string run_id = Status(socket)->Find("run_id")->string;
  REQUIRE(!run_id.empty());
  const std::string out = (dir / "pause.txt").string();
  CHECK(std::system((std::string(STANDCAL_BINARY) + " pause --socket " + socket.string() + " > " + out).c_str()) == 0);
  CHECK(ReadFile(out).find("pause: sent (run " + run_id + ",") != std::string::npos);
  CHECK(std::system((std::string(STANDCAL_BINARY) + " abort --socket " + socket.string() + " > /dev/null").c_str()) ==
        0);
  INFO(ReadFile(dir / "log"));
  CHECK(WaitExit(pid, 60) == 1);
  // A bad --socket is a usage error naming it, before anything runs.
  const std::string bad = std::string(STANDCAL_BINARY) + " run --config " + config.string() + " --data-dir " +
                          (dir / "data2").string() + " --socket relative.sock 2> " + (dir / "bad.txt").string();
  CHECK(WEXITSTATUS(std::system(bad.c_str())) == 2);
  CHECK(ReadFile(dir / "bad.txt").find("--socket") != std::string::npos);
  CHECK(!fs::exists(dir / "data2"));
  fs::remove_all(dir);
}

TEST_CASE("the daemon speaks sd_notify: READY, STATUS, WATCHDOG, STOPPING", "[e2e]") {
  const fs::path dir = TempDir("notify");
  const fs::path config = WriteConfig(dir);
  const std::string notify_path = (dir / "notify.sock").string();
  const int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, notify_path.c_str(), sizeof addr.sun_path - 1);
  REQUIRE(bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0);
  timeval tv{0, 200000};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  const pid_t pid = Spawn({"daemon", "--once", "--config", config.string(), "--data-dir", (dir / "data").string()},
                          dir / "log", {{"NOTIFY_SOCKET", notify_path}, {"WATCHDOG_USEC", "1000000"}}, true);
  std::vector<std::string> messages;
  bool exited = false;
  int code = -1;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(300);
  while (!exited && std::chrono::steady_clock::now() < deadline) {
    char buf[4096];
    const ssize_t n = recv(fd, buf, sizeof buf, 0);
    if (n > 0) messages.emplace_back(buf, size_t(n));
    int status;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
  }
  close(fd);
  INFO(ReadFile(dir / "log"));
  REQUIRE(exited);
  CHECK(code == 0);
  auto count = [&](const std::string& prefix) {
    return std::count_if(messages.begin(), messages.end(),
                         [&](const std::string& m) { return m.find(prefix) != std::string::npos; });
  };
  CHECK(count("READY=1") == 1);
  CHECK(count("STATUS=measuring") >= 1);
  CHECK(count("WATCHDOG=1") >= 2);
  CHECK(count("STOPPING=1") == 1);
  fs::remove_all(dir);
}
