// An independent Modbus client, Debian's mbpoll, against a running standsim
// process on TCP loopback. Without mbpoll (MBPOLL_PATH empty: CMake did not
// find it, or it is gone since) the case is a reported skip.
#include <unistd.h>
#include <catch2/catch.hpp>
#include <fstream>
#include <map>
#include <regex>
#include <string>

#include "sim_test_util.hpp"
#include "test_skip.hpp"

using namespace std::chrono_literals;

namespace {
// Runs mbpoll once against 127.0.0.1:port; returns {reference: value} of what it printed.
std::map<int, long> Mbpoll(int port, const std::string& args, int* status = nullptr) {
  const std::string cmd =
      std::string(MBPOLL_PATH) + " -m tcp -p " + std::to_string(port) + " -a 1 -0 -1 -o 2 " + args + " 2>&1";
  const std::string out = simtest::Run(cmd, status);
  std::map<int, long> values;
  static const std::regex line(R"(\[(\d+)\]:\s+(-?\d+))");
  for (auto it = std::sregex_iterator(out.begin(), out.end(), line); it != std::sregex_iterator(); ++it)
    values[std::stoi((*it)[1])] = std::stol((*it)[2]);
  return values;
}
std::string WriteConfig() {
  char path[] = "/tmp/standsim_mbpoll_XXXXXX.yaml";
  const int fd = mkstemps(path, 5);
  close(fd);
  std::ofstream(path) << "seed: 5\ntime_scale: 20\nmodbus: {transport: tcp, port: 0}\n";
  return path;
}
}  // namespace

TEST_CASE("mbpoll reads what mbpoll wrote, and moves the axes alone", "[sim][mbpoll]") {
  if (std::string(MBPOLL_PATH).empty() || access(MBPOLL_PATH, X_OK) != 0)
    standcal::testing::SkipTest("mbpoll not found (apt-get install mbpoll, then configure again)");
  const std::string cfg = WriteConfig();
  simtest::StandsimProcess p({STANDSIM_PATH, "--config", cfg, "--die-with-parent"});
  REQUIRE(p.lines().size() == 2);
  const int port = p.TcpPort();
  REQUIRE(port > 0);
  CHECK(p.BlockPath().rfind("/dev/pts/", 0) == 0);

  // Targets as int32, high word first (-B): 45.5° and 270°.
  int st = -1;
  Mbpoll(port, "-t 4:int -B -r 2 127.0.0.1 455000 2700000", &st);
  REQUIRE(st == 0);
  auto v = Mbpoll(port, "-t 4:int -B -r 2 -c 2 127.0.0.1");
  CHECK(v[2] == 455000);
  CHECK(v[4] == 2700000);
  // The same registers as 16-bit words: the high word comes first.
  v = Mbpoll(port, "-t 4 -r 2 -c 4 127.0.0.1");
  CHECK(v[2] == 455000 >> 16);
  CHECK(v[3] == (455000 & 0xFFFF));
  // A knob register round-trips too.
  Mbpoll(port, "-t 4 -r 100 127.0.0.1 0", &st);
  v = Mbpoll(port, "-t 4 -r 11 -c 4 127.0.0.1");
  CHECK(v[11] == 2000);  // alpha speed, 0.01 °/s

  // Enable, then move: written with mbpoll only.
  Mbpoll(port, "-t 4 -r 0 127.0.0.1 1", &st);
  REQUIRE(st == 0);
  Mbpoll(port, "-t 4 -r 0 127.0.0.1 3", &st);
  REQUIRE(st == 0);
  long a = 0, b = 0, status = 0;
  const bool reached = simtest::WaitUntil(
      [&] {
        auto act = Mbpoll(port, "-t 4:int -B -r 6 -c 2 127.0.0.1");
        auto s = Mbpoll(port, "-t 4 -r 1 127.0.0.1");
        a = act[6];
        b = act[8];
        status = s[1];
        return std::abs(a - 455000) <= 12 && std::abs(b - 2700000) <= 12 && (status & 4) && !(status & 2);
      },
      60s, 50ms);
  INFO("alpha " << a << " beta " << b << " status " << status);
  CHECK(reached);
  CHECK(p.Terminate() == 0);  // clean exit on SIGTERM
  std::remove(cfg.c_str());
}
