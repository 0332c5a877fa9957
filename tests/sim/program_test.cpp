// The standsim program itself: endpoint lines, --truth-out, config errors, SIGTERM.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <fstream>

#include "sim_test_util.hpp"

TEST_CASE("standsim: --truth-out, bad config, endpoint lines", "[sim][standsim]") {
  char path[] = "/tmp/standsim_truth_XXXXXX.yaml";
  close(mkstemps(path, 5));
  {
    simtest::StandsimProcess p({STANDSIM_PATH, "--seed", "3", "--truth-out", path});
    REQUIRE(p.lines().size() == 2);
    CHECK(p.lines()[0].rfind("modbus-tcp 127.0.0.1:", 0) == 0);
    CHECK(p.lines()[1].rfind("block-serial /dev/pts/", 0) == 0);
    CHECK(p.Terminate() == 0);
  }
  const std::string truth = simtest::Run(std::string("cat ") + path);
  CHECK(truth.find("seed: 3") != std::string::npos);
  CHECK(truth.find("dalpha_minus_alpha_star:") != std::string::npos);
  CHECK(truth.find("  A2:") != std::string::npos);
  std::remove(path);

  char bad[] = "/tmp/standsim_bad_XXXXXX.yaml";
  close(mkstemps(bad, 5));
  std::ofstream(bad) << "stand: {kapa: 1}\n";
  int st = 0;
  const std::string err = simtest::Run(std::string(STANDSIM_PATH) + " --config " + bad + " 2>&1", &st);
  CHECK(st == 2);
  CHECK(err.find("stand.kapa") != std::string::npos);
  CHECK(err.find(bad) != std::string::npos);
  std::remove(bad);
}

TEST_CASE("standsim --die-with-parent ends with its parent, SIGINT exits cleanly", "[sim][standsim]") {
  // A parent shell that starts standsim and exits after a moment.
  int out[2];
  REQUIRE(pipe(out) == 0);
  const pid_t sh = fork();
  if (sh == 0) {
    dup2(out[1], 1);
    close(out[0]);
    close(out[1]);
    const std::string script = std::string(STANDSIM_PATH) + " --die-with-parent & echo PID $!; sleep 0.5";
    execl("/bin/sh", "sh", "-c", script.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  close(out[1]);
  // The pipe reaches EOF only when both the shell and standsim have exited.
  std::string text;
  bool eof = false;
  const auto deadline = simtest::Clock::now() + std::chrono::seconds(10);
  while (!eof && simtest::Clock::now() < deadline) {
    pollfd p{out[0], POLLIN, 0};
    if (poll(&p, 1, 100) <= 0) continue;
    char buf[256];
    const ssize_t n = read(out[0], buf, sizeof buf);
    if (n <= 0)
      eof = true;
    else
      text.append(buf, static_cast<size_t>(n));
  }
  close(out[0]);
  waitpid(sh, nullptr, 0);
  INFO(text);
  CHECK(text.find("modbus-tcp 127.0.0.1:") != std::string::npos);
  CHECK(eof);
  if (!eof) {  // clean up the survivor
    const auto pos = text.find("PID ");
    if (pos != std::string::npos) kill(std::stoi(text.substr(pos + 4)), SIGKILL);
  }

  // SIGINT: exit status 0.
  simtest::StandsimProcess p({STANDSIM_PATH});
  REQUIRE(p.lines().size() == 2);
  CHECK(p.Terminate(SIGINT) == 0);
}
