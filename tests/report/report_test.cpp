#include <yaml-cpp/yaml.h>
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "daemon_test_util.hpp"
#include "standcal/report/report.hpp"

using namespace standcal;
using namespace standcal::store;
using namespace standcal::report;
using standcal::daemon::testing::TempDir;
namespace fs = std::filesystem;

namespace {

ReportData Sample() {
  ReportData d;
  d.metadata.run_id = "20240501T101530Z-3fa2";
  d.metadata.block_serial = "BLK-0042";
  d.metadata.stand = "stand <A> & B";
  d.metadata.config_hash = "0123456789abcdef0123456789abcdef";
  d.metadata.software_version = "0.1.0";
  d.metadata.started_utc = "2024-05-01T10:15:30.000Z";
  d.metadata.finished_utc = "2024-05-01T12:15:30.000Z";
  d.metadata.generated_utc = "2024-05-01T12:16:00.000Z";
  d.metadata.state = "completed";
  d.metadata.coarse_calibration_used = true;
  d.metadata.convention = "A1";
  d.metadata.sigma = 5e-6;
  d.metadata.accel_unit = "m/s2";
  const double angles[][2] = {{2, 68}, {90, 178}, {270, 182}, {178, 90}, {358, 263}, {182, 245}};
  for (int i = 0; i < 6; ++i) {
    ReportPosition p;
    p.index = i;
    p.planned_alpha_deg = angles[i][0];
    p.planned_beta_deg = angles[i][1];
    p.reached_alpha_deg = angles[i][0] + 1e-4;
    p.reached_beta_deg = angles[i][1] - 1e-4;
    p.passed = i != 2;
    p.attempts = i == 1 ? 2 : 1;
    p.measured = i != 5;
    if (!p.measured) {
      p.passed = false;
      p.attempts = 0;
    }
    if (i == 2) p.failures = {"accelerometer 2: spread 2e-3 > accel_spread_max 1e-3", "alpha: trend, \"quoted\""};
    for (int k = 0; k < 3; ++k) p.accel[k] = {0.1 * k + i, 1e-5, 1e-8};
    if (p.measured && p.passed) p.residual = {(i - 2) * 2e-6, (3 - i) * 1.5e-6, (i % 2 ? 1 : -1) * 4e-6};
    d.positions.push_back(p);
  }
  ReportParameter kappa{"κ", 1.0 / 3.0 * 1e-4, 5e-6, "rad", 1.0 / 3.0 * 1e-4 + 2e-6, std::nullopt, std::nullopt};
  ReportParameter scale{"U11+", 2.5e-3, 1.03e-5, "1", 2.5e-3 - 1.5e-5, 2.49e-3, 3e-5};  // bound violated
  ReportParameter bias{"w1", -1.2e-4, 5.25e-6, "g", std::nullopt, -1.19e-4, 1.5e-5};
  ReportParameter odd{"a<b&c", 0, 1e-6, "rad", 0.0, std::nullopt, std::nullopt};
  d.parameters = {kappa, scale, bias, odd};
  return d;
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"')
        quoted = false;
      else
        cur += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

std::size_t Count(const std::string& s, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t at = s.find(needle); at != std::string::npos; at = s.find(needle, at + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("ReportYaml: parameters at full precision, truth only when known, checks, metadata") {
  const ReportData d = Sample();
  YAML::Node y = YAML::Load(ReportYaml(d));
  REQUIRE(y["parameters"].IsSequence());
  REQUIRE(y["parameters"].size() == 4);
  const YAML::Node k = y["parameters"][0];
  CHECK(k["name"].as<std::string>() == "κ");
  CHECK(k["estimate"].as<double>() == d.parameters[0].estimate);  // bit-exact
  CHECK(k["guaranteed_error"].as<double>() == 5e-6);
  CHECK(k["unit"].as<std::string>() == "rad");
  CHECK(k["truth"].as<double>() == *d.parameters[0].truth);
  CHECK_FALSE(k["least_squares_estimate"].IsDefined());
  CHECK_FALSE(y["parameters"][2]["truth"].IsDefined());
  CHECK(y["parameters"][2]["least_squares_worst_case_error"].as<double>() == 1.5e-5);

  CHECK(y["checks"]["positions_planned"].as<int>() == 6);
  CHECK(y["checks"]["positions_passed"].as<int>() == 4);
  CHECK(y["checks"]["positions_failed"].as<int>() == 1);
  CHECK(y["checks"]["positions_remeasured"].as<int>() == 1);
  CHECK(y["checks"]["positions_not_measured"].as<int>() == 1);
  REQUIRE(y["checks"]["failures"].size() == 1);
  CHECK(y["checks"]["failures"][0]["index"].as<int>() == 2);
  CHECK(y["checks"]["failures"][0]["reasons"][1].as<std::string>() == "alpha: trend, \"quoted\"");

  CHECK(y["metadata"]["run_id"].as<std::string>() == d.metadata.run_id);
  CHECK(y["metadata"]["stand"].as<std::string>() == "stand <A> & B");
  CHECK(y["metadata"]["coarse_calibration_used"].as<bool>());
  CHECK(y["metadata"]["sigma"].as<double>() == 5e-6);
  CHECK(y["metadata"]["generated_utc"].as<std::string>() == "2024-05-01T12:16:00.000Z");
}

TEST_CASE("PositionsCsv: one row per position, every row as wide as the header") {
  const ReportData d = Sample();
  std::istringstream in(PositionsCsv(d));
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = SplitCsvLine(line);
  CHECK(header.front() == "index");
  CHECK(header.back() == "failures");
  int rows = 0;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = SplitCsvLine(line);
    REQUIRE(f.size() == header.size());
    if (rows == 2) {
      CHECK(f[3] == "0");  // passed
      CHECK(f.back() == "accelerometer 2: spread 2e-3 > accel_spread_max 1e-3; alpha: trend, \"quoted\"");
    }
    if (rows == 1) CHECK(f[4] == "1");                // re-measured
    if (rows == 0) CHECK(std::stod(f[7]) == 2.0001);  // reached alpha, full precision
    if (rows == 5) CHECK(f[2] == "0");                // not measured
    ++rows;
  }
  CHECK(rows == 6);
}

TEST_CASE("ReportSvg and ReportHtml: self-contained, escaped, all three charts") {
  const ReportData d = Sample();
  const std::string svg = ReportSvg(d);
  CHECK(svg.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\"", 0) == 0);
  CHECK(Count(svg, "<svg") == 4);  // outer + 3 charts
  CHECK(Count(svg, "</svg>") == 4);
  CHECK(svg.find("stand &lt;A&gt; &amp; B") != std::string::npos);
  CHECK(svg.find("a&lt;b&amp;c") != std::string::npos);
  CHECK(svg.find("a<b&c") == std::string::npos);
  CHECK(svg.find("nan") == std::string::npos);
  CHECK(svg.find("Calibration positions") != std::string::npos);
  CHECK(svg.find("Residuals per position") != std::string::npos);
  CHECK(svg.find("guaranteed error bounds") != std::string::npos);
  CHECK(svg.find("α, outer-axis angle (°)") != std::string::npos);
  CHECK(svg.find("residual / σ") != std::string::npos);  // σ known: σ units

  const std::string html = ReportHtml(d);
  CHECK(html.rfind("<!DOCTYPE html>", 0) == 0);
  CHECK(Count(html, "<svg") == 3);
  CHECK(html.find("<script") == std::string::npos);
  CHECK(html.find("src=") == std::string::npos);
  CHECK(html.find("<link") == std::string::npos);
  CHECK(html.find("href=") == std::string::npos);
  CHECK(html.find("charset=\"utf-8\"") != std::string::npos);
  CHECK(html.find("accelerometer 2: spread") != std::string::npos);
}

TEST_CASE("ResidualsChart without σ uses µg - no residuals or parameters still draws") {
  ReportData d = Sample();
  d.metadata.sigma.reset();
  CHECK(ReportSvg(d).find("residual (µg") != std::string::npos);
  ReportData empty;
  const std::string svg = ReportSvg(empty);
  CHECK(svg.find("No residuals were computed") != std::string::npos);
  CHECK(svg.find("No estimates") != std::string::npos);
}

TEST_CASE("WriteReport writes the four files atomically") {
  TempDir dir;
  Result<ReportFiles> files = WriteReport(Sample(), dir / "report");
  REQUIRE(files.ok());
  for (const std::string& f : {files->yaml, files->csv, files->svg, files->html}) {
    INFO(f);
    CHECK(fs::file_size(f) > 100);
  }
  for (const auto& e : fs::directory_iterator(dir / "report"))  // no temporary file stays
    CHECK(e.path().filename().string().find(".tmp") == std::string::npos);
  CHECK(YAML::LoadFile(files->yaml)["parameters"].size() == 4);
  // Rewriting replaces the old report.
  ReportData d = Sample();
  d.parameters.pop_back();
  REQUIRE(WriteReport(d, dir / "report").ok());
  CHECK(YAML::LoadFile(files->yaml)["parameters"].size() == 3);
}

TEST_CASE("ReportPositionsFromStore: latest passing attempt, else latest, else not measured") {
  std::vector<PlannedPosition> plan = {{0, 2, 68}, {1, 90, 178}, {2, 270, 182}, {3, 178, 90}};
  auto attempt = [](int index, int n, bool passed, double a1) {
    MeasuredPosition m;
    m.index = index;
    m.attempt = n;
    m.passed = passed;
    m.reached_alpha_deg = 1;
    m.accel[0].kept.mean = a1;
    if (!passed) m.failures = {"bad " + std::to_string(n)};
    return m;
  };
  std::vector<MeasuredPosition> stored = {attempt(0, 1, true, 10),  attempt(1, 1, false, 20), attempt(1, 2, true, 21),
                                          attempt(2, 1, false, 30), attempt(2, 2, false, 31), attempt(1, 3, false, 22)};
  std::vector<ReportPosition> rows = ReportPositionsFromStore(plan, stored);
  REQUIRE(rows.size() == 4);
  CHECK(rows[0].passed);
  CHECK(rows[0].attempts == 1);
  CHECK(rows[1].passed);
  CHECK(rows[1].attempts == 3);
  CHECK(rows[1].accel[0].mean == 21);  // the passing attempt, not the later failed one
  CHECK(rows[1].remeasured());
  CHECK_FALSE(rows[2].passed);
  CHECK(rows[2].accel[0].mean == 31);
  CHECK(rows[2].failures == std::vector<std::string>{"bad 2"});
  CHECK_FALSE(rows[3].measured);
  CHECK(rows[3].attempts == 0);
  CHECK(rows[3].planned_alpha_deg == 178);
}
