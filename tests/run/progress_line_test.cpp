// The foreground progress line (progress_line.hpp): its text, and that the
// real binary draws it on a terminal only.
#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <yaml-cpp/yaml.h>

#include "daemon_test_util.hpp"
#include "standcal/run/progress_line.hpp"

using namespace standcal;
using namespace standcal::control;
using namespace standcal::run;
namespace fs = std::filesystem;

TEST_CASE("progress line: position i of N, the phase, elapsed time and ETA") {
  StatusSnapshot s;
  s.position = 12;
  s.positions_total = 27;
  s.phase = RunPhase::kMeasuring;
  s.eta_s = 250.4;
  CHECK(FormatProgressLine(s, WallSeconds(185)) == "[12/27] measuring  elapsed 3:05  ETA 4:10");
  s.eta_s = std::numeric_limits<double>::quiet_NaN();  // not known before the first position
  s.phase = RunPhase::kMoving;
  CHECK(FormatProgressLine(s, WallSeconds(3725)) == "[12/27] moving     elapsed 1:02:05  ETA -");
}

namespace {
std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST_CASE("progress line: drawn in place on a terminal, absent when the output is a file") {
  if (std::system("command -v script >/dev/null 2>&1") != 0) {
    WARN("skipped: script(1) (bsdutils) is missing, no pseudo-terminal for the run");
    std::exit(77);
  }
  daemon::testing::TempDir dir;
  const fs::path config = dir / "fake.yaml";  // a fake stand: the whole run in-process, in virtual time
  YAML::Node c = YAML::LoadFile(std::string(STANDCAL_SHIPPED_CONFIG_DIR) + "/demo.yaml");
  c["grid"]["alpha"] = std::vector<double>{0, 360, 30};
  c["grid"]["beta"] = std::vector<double>{0, 360, 30};
  c["plan"]["joint"] = false;
  c["hardware"]["backend"] = "fake";
  YAML::Emitter out;
  out << c;
  std::ofstream(config) << out.c_str() << "\n";
  const std::string run = std::string(STANDCAL_BINARY) + " run --config " + config.string() + " --data-dir ";
  // On a pseudo-terminal (script(1) gives the run one).
  const fs::path tty_log = dir / "tty.log";
  const std::string on_tty = "script -qefc '" + run + (dir / "a") + "' " + tty_log.string() + " >/dev/null 2>&1";
  REQUIRE(std::system(on_tty.c_str()) == 0);
  const std::string tty = Slurp(tty_log);
  CHECK(tty.find("\r\033[K[1/") != std::string::npos);
  CHECK(tty.find(" elapsed ") != std::string::npos);
  CHECK(tty.find("  ETA ") != std::string::npos);
  // Into a file: the per-position lines only.
  const fs::path file_log = dir / "file.log";
  REQUIRE(std::system((run + (dir / "b") + " > " + file_log.string() + " 2>&1").c_str()) == 0);
  const std::string file = Slurp(file_log);
  CHECK(file.find("attempt 1  ok") != std::string::npos);
  CHECK(file.find('\r') == std::string::npos);
  CHECK(file.find(" elapsed ") == std::string::npos);
}
