// One process per data directory and stand (docs/daemon.md §9), with the
// real binary: a second `standcal run` or `standcal daemon` on a busy data
// directory is refused at once, naming the holder's PID, and the holder goes
// on; the lock goes with its holder. A daemon started by hand on a machine
// without the service's group still serves its control socket.
#include <catch2/catch.hpp>

#include <chrono>

#include "e2e_util.hpp"
#include "standcal/control/control_socket.hpp"

using namespace e2e;

namespace {

std::string LockHolderPid(const fs::path& data) {
  const std::string text = ReadFile(data / "standcal.lock");
  return text.substr(0, text.find('\n'));
}

// `standcal args…` to its exit (at most 60 s): exit code, log, wall seconds.
struct Refusal {
  int code;
  std::string log;
  double seconds;
};
Refusal RunToExit(const std::vector<std::string>& args, const fs::path& log) {
  const auto t0 = std::chrono::steady_clock::now();
  const int code = WaitExit(Spawn(args, log), 60);
  return {code, ReadFile(log), std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
}

}  // namespace

TEST_CASE("one process per data directory: a second run and a daemon are refused naming the first, it completes",
          "[e2e][lock]") {
  const fs::path dir = TempDir("lock"), data = dir / "data";
  // Slow enough (20× real time) that the first is still measuring while the others are tried.
  const fs::path config = WriteConfig(dir, [](YAML::Node& c) { c["hardware"]["simulator"]["time_scale"] = 20; });
  const pid_t first = Spawn({"run", "--config", config.string(), "--data-dir", data.string()}, dir / "log0");
  REQUIRE(WaitFor([&] { return LockHolderPid(data) == std::to_string(first); }, 60));
  const std::string named = "data directory " + data.string() + " is in use by process " + std::to_string(first);

  const Refusal run = RunToExit({"run", "--config", config.string(), "--data-dir", data.string()}, dir / "log1");
  INFO(run.log);
  CHECK(run.code == 1);
  CHECK(run.log.find(named) != std::string::npos);
  CHECK(run.log.find("(standcal run --config") != std::string::npos);  // the holder's command line
  CHECK(run.log.find("stand: simulated") != std::string::npos);        // what it drives
  CHECK(run.seconds < 10);  // refused, not waiting (measured: well under a second)

  const Refusal daemon = RunToExit(
      {"daemon", "--once", "--config", config.string(), "--data-dir", data.string(), "--socket", (dir / "s").string()},
      dir / "log2");
  INFO(daemon.log);
  CHECK(daemon.code == 1);
  CHECK(daemon.log.find(named) != std::string::npos);
  REQUIRE(ProcessAlive(first));  // the refusals happened while it ran

  const int code = WaitExit(first, 300);
  INFO(ReadFile(dir / "log0"));
  CHECK(code == 0);
  int runs = 0;
  for (const auto& e : fs::directory_iterator(data)) runs += e.is_directory();
  CHECK(runs == 1);  // the refused ones made no run of their own
  // Released with its holder: the next run on the directory resumes nothing and is not refused.
  CHECK(LockHolderPid(data).empty());
}

TEST_CASE("a daemon started by hand without the service's group serves its socket to the invoking user",
          "[e2e][lock]") {
  const fs::path dir = TempDir("nogroup"), data = dir / "data", socket = dir / "control.sock";
  const fs::path config = WriteConfig(dir, [](YAML::Node& c) {
    c["hardware"]["backend"] = "fake";
    c["queue"]["run_at_start"] = false;
    c["control"]["group"] = "standcal-test-no-such-group";
  });
  const pid_t daemon = Spawn(
      {"daemon", "--config", config.string(), "--data-dir", data.string(), "--socket", socket.string()}, dir / "log");
  const bool answered = WaitFor(
      [&] {
        auto reply = standcal::control::SendControlRequest(socket.string(), "{\"cmd\":\"status\"}",
                                                          std::chrono::milliseconds(500));
        return reply.ok() && reply->find("\"ok\":true") != std::string::npos;
      },
      60);
  INFO(ReadFile(dir / "log"));
  CHECK(answered);
  CHECK(ReadFile(dir / "log").find("control.group 'standcal-test-no-such-group' does not exist") != std::string::npos);
  CHECK((fs::status(socket).permissions() & fs::perms::others_all) == fs::perms::none);
  // And a second daemon on its directory is refused, naming it.
  const Refusal second =
      RunToExit({"daemon", "--config", config.string(), "--data-dir", data.string(), "--socket", (dir / "s2").string()},
                dir / "log2");
  INFO(second.log);
  CHECK(second.code == 1);
  CHECK(second.log.find("is in use by process " + std::to_string(daemon)) != std::string::npos);
  ::kill(daemon, SIGTERM);
  CHECK(WaitExit(daemon, 60) == 0);
}
