// `standcal apply` over the real binary: CSV in, CSV out, files or pipes.
#include <sys/wait.h>

#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "calibration_test_util.hpp"
#include "cli_test_util.hpp"
#include "standcal/calibration/calibration_file.hpp"
#include "standcal/calibration/compensation.hpp"

using namespace standcal::calibration;
using calibration_test::TempDir;
namespace fs = std::filesystem;

namespace {

std::vector<std::vector<std::string>> Rows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::string field;
    std::istringstream l(line);
    while (std::getline(l, field, ',')) fields.push_back(field);
    if (!line.empty() && line.back() == ',') fields.push_back("");
    rows.push_back(fields);
  }
  return rows;
}

// The names in `dir` that are not the files a test made: a temporary file
// left behind shows up here.
std::vector<std::string> Leftovers(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp") != std::string::npos) names.push_back(e.path().string());
  return names;
}

struct Fixture {
  TempDir dir;
  Calibration cal;
  std::string file;
  Fixture() {
    CalibrationResult r = BuildCalibration(calibration_test::SampleInput());
    REQUIRE(r.ok());
    cal = *r.calibration;
    file = dir / "calibration.yaml";
    REQUIRE(WriteCalibrationFile(cal, file).empty());
  }
};

const double kReadings[][3] = {{0.01, -0.02, 9.81}, {-9.8, 0.3, 0.2}, {4.1, -5.5, -6.7}, {0.0, 9.81, 0.0}};

}  // namespace

TEST_CASE("standcal apply compensates a CSV of readings into f1..f3 with bounds, other columns copied") {
  Fixture fx;
  {
    std::ofstream in(fx.dir / "in.csv");
    in << "t,a1,a2,a3,note\n";
    for (int i = 0; i < 4; ++i)
      in << i * 0.1 << "," << kReadings[i][0] << "," << kReadings[i][1] << "," << kReadings[i][2] << ",\"x, y\"\n";
  }
  REQUIRE(cli_test::RunStandcal("apply --calibration " + fx.file + " --in " + (fx.dir / "in.csv") + " --out " +
                                (fx.dir / "out.csv") + " 2> " + (fx.dir / "err")) == 0);
  CHECK(cli_test::ReadAll(fx.dir / "err").find("4 samples compensated") != std::string::npos);
  CHECK(Leftovers(fx.dir.path()).empty());
  const auto rows = Rows(cli_test::ReadAll(fx.dir / "out.csv"));
  REQUIRE(rows.size() == 5);
  CHECK(rows[0] ==
        std::vector<std::string>{"t", "a1", "a2", "a3", "note", "f1", "f2", "f3", "f1_bound", "f2_bound", "f3_bound"});
  for (int i = 0; i < 4; ++i) {
    const auto& r = rows[i + 1];
    REQUIRE(r.size() == 12);  // the quoted note holds a comma: split in two by this simple reader
    CHECK(r[4] + "," + r[5] == "\"x, y\"");
    const Eigen::Vector3d reading(kReadings[i][0], kReadings[i][1], kReadings[i][2]);
    const CompensatedSample expected = CompensateWithBound(fx.cal, reading);
    for (int p = 0; p < 3; ++p) {
      CHECK(std::stod(r[6 + p]) == expected.force(p));  // 17 digits: exact
      CHECK(std::stod(r[9 + p]) == Approx(expected.bound(p)).epsilon(1e-2));
    }
  }
}

TEST_CASE(
    "standcal apply reads standard input and writes standard output, counts are scaled by the file's counts_scale") {
  Fixture fx;
  {
    std::ofstream in(fx.dir / "in.csv");
    in << "a1_counts,a2_counts,a3_counts\r\n";  // CRLF accepted
    in << "10000,-20000,9810000\r\n";
  }
  REQUIRE(cli_test::RunStandcal("apply --calibration " + fx.file + " < " + (fx.dir / "in.csv") + " > " +
                                (fx.dir / "out.csv") + " 2>/dev/null") == 0);
  const auto rows = Rows(cli_test::ReadAll(fx.dir / "out.csv"));
  REQUIRE(rows.size() == 2);
  const Eigen::Vector3d f = Compensate(fx.cal, Eigen::Vector3d(10000, -20000, 9810000) * 1e-6);
  for (int p = 0; p < 3; ++p) CHECK(std::stod(rows[1][3 + p]) == f(p));
}

TEST_CASE(
    "standcal apply: a bad row fails with its line and column and leaves no output file, a bad calibration is a usage "
    "error") {
  Fixture fx;
  {
    std::ofstream in(fx.dir / "in.csv");
    in << "a1,a2,a3\n0,0,9.81\n0,abc,9.81\n";
  }
  const std::string out = fx.dir / "out.csv";
  CHECK(cli_test::RunStandcal("apply --calibration " + fx.file + " --in " + (fx.dir / "in.csv") + " --out " + out +
                              " 2> " + (fx.dir / "err")) == 1);
  CHECK(cli_test::ReadAll(fx.dir / "err").find("in.csv line 3 column 2: 'abc' is not a finite number") !=
        std::string::npos);
  CHECK_FALSE(fs::exists(out));
  CHECK(Leftovers(fx.dir.path()).empty());

  {
    std::ofstream in(fx.dir / "noheader.csv");
    in << "x,y,z\n1,2,3\n";
  }
  CHECK(cli_test::RunStandcal("apply --calibration " + fx.file + " --in " + (fx.dir / "noheader.csv") + " 2> " +
                              (fx.dir / "err") + " >/dev/null") == 1);
  CHECK(cli_test::ReadAll(fx.dir / "err").find("the header must name the readings") != std::string::npos);

  std::string text = cli_test::ReadAll(fx.file);
  text.replace(text.find("standcal-calibration/1"), 22, "standcal-calibration/9");
  std::ofstream(fx.dir / "newer.yaml") << text;
  CHECK(cli_test::RunStandcal("apply --calibration " + (fx.dir / "newer.yaml") + " --in " + (fx.dir / "in.csv") +
                              " 2> " + (fx.dir / "err") + " >/dev/null") == 2);
  CHECK(cli_test::ReadAll(fx.dir / "err").find("newer.yaml: key 'schema': 'standcal-calibration/9'") !=
        std::string::npos);
  CHECK(cli_test::RunStandcal("apply --in x.csv 2>/dev/null") == 2);
  CHECK(cli_test::RunStandcal("apply --calibration 2>/dev/null") == 2);
}
