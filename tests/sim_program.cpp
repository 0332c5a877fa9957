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
