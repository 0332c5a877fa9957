// The block history: the registry (DIR/block_history.sqlite), the comparison
// of a block's runs, `standcal history`, and a run's calibration from its
// configuration and estimates.
#include <sqlite3.h>
#include <sys/wait.h>

#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli_test_util.hpp"
#include "daemon_test_util.hpp"
#include "standcal/calibration/calibration_file.hpp"
#include "standcal/report/block_history.hpp"
#include "standcal/run/run_calibration.hpp"
#include "standcal/store/block_registry.hpp"

using namespace standcal;
using namespace standcal::settings;
using namespace standcal::store;
using namespace standcal::report;
using namespace standcal::run;
using standcal::daemon::testing::TempDir;
namespace fs = std::filesystem;

namespace {

// A registered run of block `serial` whose block parameters are the same
// every time (estimate 1e-3·(k+1), guaranteed error 4e-5), `shift` added to U11_plus.
RegisteredRun Run(const std::string& run_id, const std::string& finished, double shift = 0,
                  const std::string& serial = "BLK-7") {
  RegisteredRun r;
  r.run_id = run_id;
  r.block_serial = serial;
  r.stand = "stand 1";
  r.run_started_utc = finished.substr(0, 11) + "08:00:00.000Z";
  r.run_finished_utc = finished;
  r.software_version = "0.1.0";
  r.config_hash = "abc";
  r.convention = "A1";
  r.sigma = 2e-5;
  r.g_model = 9.81;
  r.reading_unit = "m/s2";
  r.calibration_yaml = "schema: standcal-calibration/1\n";
  int k = 0;
  for (const auto& s : calibration::ParameterSpecs()) {
    calibration::ParameterValue p;
    p.name = s.name;
    p.unit = s.unit;
    // Small run-to-run scatter, well inside the bounds.
    p.estimate = 1e-3 * (k + 1) + 3e-6 * ((run_id.back() - '0') % 3 - 1);
    p.guaranteed_error = 4e-5;
    if (p.name == "U11_plus") p.estimate += shift;
    if (k == 4) p.a_posteriori = calibration::Interval{p.estimate, 1e-5};
    r.parameters.push_back(p);
    ++k;
  }
  return r;
}

}  // namespace

TEST_CASE(
    "block registry: created on first use, a run registered once, again unchanged, replaced when its estimates "
    "change") {
  TempDir dir;
  auto reg = BlockRegistry::Open(dir.path(), BlockRegistry::Mode::kReadWrite);
  REQUIRE(reg.ok());
  CHECK(reg->file() == dir / "block_history.sqlite");
  const RegisteredRun a = Run("r1", "2026-01-10T10:00:00.000Z");
  REQUIRE(reg->Register(a).value() == RegisterOutcome::kAdded);
  CHECK(reg->Register(a).value() == RegisterOutcome::kUnchanged);
  RegisteredRun changed = a;
  changed.parameters[3].estimate += 1e-6;
  changed.software_version = "0.2.0";
  CHECK(reg->Register(changed).value() == RegisterOutcome::kUpdated);
  REQUIRE(reg->Register(Run("r2", "2026-01-09T10:00:00.000Z")).ok());
  REQUIRE(reg->Register(Run("x1", "2026-01-11T10:00:00.000Z", 0, "OTHER")).ok());

  // Reopened read-only: one entry per run, oldest first, every number as registered.
  auto ro = BlockRegistry::Open(dir.path(), BlockRegistry::Mode::kReadOnly);
  REQUIRE(ro.ok());
  auto runs = ro->Runs("BLK-7");
  REQUIRE(runs.ok());
  REQUIRE(runs->size() == 2);
  CHECK(runs.value()[0].run_id == "r2");
  const RegisteredRun& r1 = runs.value()[1];
  CHECK(r1.run_id == "r1");
  CHECK(r1.software_version == "0.2.0");
  CHECK(r1.sigma == 2e-5);
  CHECK(!r1.registered_utc.empty());
  REQUIRE(r1.parameters.size() == 18);
  for (std::size_t i = 0; i < 18; ++i) {
    CHECK(r1.parameters[i].name == changed.parameters[i].name);
    CHECK(r1.parameters[i].estimate == changed.parameters[i].estimate);
    CHECK(r1.parameters[i].guaranteed_error == changed.parameters[i].guaranteed_error);
    CHECK(r1.parameters[i].a_posteriori.has_value() == (i == 4));
  }
  CHECK(r1.parameters[4].a_posteriori->half_width == 1e-5);
  CHECK(ro->Blocks().value() == std::vector<std::string>{"BLK-7", "OTHER"});
  CHECK(ro->Runs("nobody").value().empty());
}

TEST_CASE("block registry: refuses another SQLite file and a missing registry, names the file") {
  TempDir dir;
  auto missing = BlockRegistry::Open(dir.path(), BlockRegistry::Mode::kReadOnly);
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().message.find("no block history here") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "block_history.sqlite"));  // read-only never creates

  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open((dir / "block_history.sqlite").c_str(), &db) == SQLITE_OK);
  REQUIRE(sqlite3_exec(db, "CREATE TABLE t (x); INSERT INTO t VALUES (1);", nullptr, nullptr, nullptr) == SQLITE_OK);
  sqlite3_close(db);
  for (auto mode : {BlockRegistry::Mode::kReadWrite, BlockRegistry::Mode::kReadOnly}) {
    auto other = BlockRegistry::Open(dir.path(), mode);
    REQUIRE_FALSE(other.ok());
    CHECK(other.error().message.find("block_history.sqlite: not a standcal block history") != std::string::npos);
  }
  // Left as it was.
  REQUIRE(sqlite3_open((dir / "block_history.sqlite").c_str(), &db) == SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db, "SELECT COUNT(*) FROM t", -1, &st, nullptr);
  REQUIRE(sqlite3_step(st) == SQLITE_ROW);
  CHECK(sqlite3_column_int(st, 0) == 1);
  sqlite3_finalize(st);
  sqlite3_close(db);
}

TEST_CASE(
    "history: three runs of a block and a fourth whose scale factor moved by 10 bounds: four rows, the fourth flagged "
    "for it") {
  TempDir dir;
  {
    auto reg = BlockRegistry::Open(dir.path(), BlockRegistry::Mode::kReadWrite);
    REQUIRE(reg.ok());
    REQUIRE(reg->Register(Run("20260101T100000Z-0001", "2026-01-01T12:00:00.000Z")).ok());
    REQUIRE(reg->Register(Run("20260201T100000Z-0002", "2026-02-01T12:00:00.000Z")).ok());
    REQUIRE(reg->Register(Run("20260301T100000Z-0003", "2026-03-01T12:00:00.000Z")).ok());
    REQUIRE(reg->Register(Run("20260401T100000Z-0004", "2026-04-01T12:00:00.000Z", 10 * 4e-5)).ok());
    REQUIRE(reg->Register(Run("20260102T100000Z-0009", "2026-01-02T12:00:00.000Z", 0, "BLK-8")).ok());
  }
  auto reg = BlockRegistry::Open(dir.path(), BlockRegistry::Mode::kReadOnly);
  const BlockHistory h = AnalyseBlockHistory("BLK-7", reg->Runs("BLK-7").value());
  REQUIRE(h.rows.size() == 4);
  CHECK(h.FlaggedRuns() == 1);
  for (int i = 0; i < 3; ++i) CHECK_FALSE(h.rows[i].flagged());
  REQUIRE(h.rows[3].flagged());
  REQUIRE(h.rows[3].disagreements.size() == 3);  // with each of the three before it
  for (int j = 0; j < 3; ++j) {
    const RunDisagreement& d = h.rows[3].disagreements[j];
    CHECK(d.earlier == j);
    REQUIRE(d.parameters.size() == 1);
    CHECK(d.parameters[0].name == "U11_plus");
    CHECK(d.parameters[0].allowed == Approx(8e-5));
    CHECK(d.parameters[0].difference == Approx(4e-4).margin(1e-5));
  }

  // The same through the binary: table, JSON and the figure.
  const std::string svg = dir / "h.svg";
  REQUIRE(cli_test::RunStandcal("history --data-dir " + dir.path() + " --block BLK-7 --svg " + svg + " > " +
                                (dir / "out.txt")) == 0);
  const std::string table = cli_test::ReadAll(dir / "out.txt");
  CHECK(table.find("block BLK-7: 4 registered runs, 1 flagged") != std::string::npos);
  CHECK(table.find("CHANGED vs #1 #2 #3") != std::string::npos);
  CHECK(table.find("U11_plus differs by 0.000") != std::string::npos);
  CHECK(table.find("the block changed, or σ was too small") != std::string::npos);
  int rows = 0;
  for (const char* id :
       {"20260101T100000Z-0001", "20260201T100000Z-0002", "20260301T100000Z-0003", "20260401T100000Z-0004"})
    rows += table.find(std::string(id) + "  2026-") != std::string::npos;
  CHECK(rows == 4);
  CHECK(table.find("20260102T100000Z-0009") == std::string::npos);  // another block
  const std::string figure = cli_test::ReadAll(svg);
  CHECK(figure.rfind("<svg ", 0) == 0);
  CHECK(figure.find("U11_plus") != std::string::npos);
  CHECK(figure.find("#d62728") != std::string::npos);  // the flagged run in red
  CHECK(figure.find("theta1 (rad)") != std::string::npos);

  REQUIRE(cli_test::RunStandcal("history --json --data-dir " + dir.path() + " --block BLK-7 --svg " + svg + " > " +
                                (dir / "out.json")) == 0);
  const std::string json = cli_test::ReadAll(dir / "out.json");
  CHECK(json.find("\"flagged_runs\":1") != std::string::npos);
  CHECK(json.find("\"earlier_run_id\":\"20260101T100000Z-0001\",\"parameters\":[{\"name\":\"U11_plus\"") !=
        std::string::npos);
  std::size_t flagged_true = 0;
  for (std::size_t at = json.find("\"flagged\":true"); at != std::string::npos;
       at = json.find("\"flagged\":true", at + 1))
    ++flagged_true;
  CHECK(flagged_true == 1);

  CHECK(cli_test::RunStandcal("history --data-dir " + dir.path() + " --block NOPE 2> " + (dir / "err")) == 1);
  CHECK(cli_test::ReadAll(dir / "err").find("registered blocks: BLK-7, BLK-8") != std::string::npos);
  CHECK(cli_test::RunStandcal("history --data-dir " + dir.path() + " 2>/dev/null") == 2);
}

TEST_CASE(
    "history: runs are compared only where the comparison means something, a-posteriori intervals also prove a "
    "change") {
  RegisteredRun a = Run("a0", "2026-01-01T12:00:00.000Z"), b = Run("b0", "2026-02-01T12:00:00.000Z");
  // Mounting angles and stand errors move freely (remounting, another stand): no flag.
  for (auto& p : b.parameters)
    if (p.name == "theta1" || p.name == "kappa") p.estimate += 1.0;
  CHECK_FALSE(AnalyseBlockHistory("BLK-7", {a, b}).rows[1].flagged());
  // Another convention: misalignments are not compared (A1's Γ21 is twice A2's).
  RegisteredRun c = b;
  c.convention = "A2";
  for (auto& p : c.parameters)
    if (p.name == "Gamma21") p.estimate /= 2;
  const BlockHistory hc = AnalyseBlockHistory("BLK-7", {a, c});
  CHECK_FALSE(hc.rows[1].flagged());
  REQUIRE(hc.rows[1].notes.size() == 1);
  CHECK(hc.rows[1].notes[0].find("misalignments not compared") != std::string::npos);
  // Inside the guaranteed bounds but outside both a-posteriori intervals (U11_minus, k = 4).
  RegisteredRun d = b;
  d.parameters[4].estimate += 5e-5;
  d.parameters[4].a_posteriori->estimate += 5e-5;
  const BlockHistory hd = AnalyseBlockHistory("BLK-7", {a, d});
  REQUIRE(hd.rows[1].flagged());
  CHECK(hd.rows[1].disagreements[0].parameters[0].name == "U11_minus");
  CHECK(hd.rows[1].disagreements[0].parameters[0].a_posteriori);
}

TEST_CASE(
    "a run's calibration from its configuration and estimates: ĝ, unit, counts scale, convention, written and "
    "registered") {
  const DaemonConfig config = LoadDaemonConfig(std::string(STANDCAL_SHIPPED_CONFIG_DIR) + "/demo.yaml");
  RunMetadata meta;
  meta.run_id = "20260105T101010Z-abcd";
  meta.block_serial = "SIM-0001";
  meta.stand = "standsim";
  meta.created_utc = "2026-01-05T10:10:10.000Z";
  meta.updated_utc = "2026-01-05T10:20:10.000Z";
  meta.config_hash = "feed";
  std::vector<estimator::ParameterEstimate> estimates;
  for (const auto& t : estimator::Targets(config.plan.convention)) {
    estimator::ParameterEstimate e;
    e.name = t.name;
    e.unit = t.unit;
    e.estimate = 1e-4;
    e.guaranteed_error = 3e-5;
    estimates.push_back(e);
  }
  const calibration::CalibrationInput in = CalibrationInputForRun(config, meta, estimates);
  CHECK(in.metadata.g_model == 9.81);
  CHECK(in.metadata.reading_unit == "m/s2");
  CHECK(in.metadata.counts_scale == config.block.scale);
  CHECK(in.metadata.convention == "A1");
  CHECK(in.metadata.sigma == 2e-5);
  CHECK(in.metadata.run_finished_utc == meta.updated_utc);

  TempDir data;
  fs::create_directories(data / meta.run_id);
  auto w = WriteRunCalibration(config, meta, estimates, data / meta.run_id, data.path());
  REQUIRE(w.ok());
  CHECK(w->registered == RegisterOutcome::kAdded);
  const calibration::CalibrationResult loaded = calibration::LoadCalibrationFile(w->file);
  INFO(loaded.error);
  REQUIRE(loaded.ok());
  CHECK(loaded.calibration->metadata.block_serial == "SIM-0001");
  CHECK(loaded.calibration->bias(0) == Approx(9.81e-4));
  auto again = WriteRunCalibration(config, meta, estimates, data / meta.run_id, data.path());
  REQUIRE(again.ok());
  CHECK(again->registered == RegisterOutcome::kUnchanged);

  // No bound, no calibration: nothing is written.
  estimates[0].guaranteed_error.reset();
  fs::remove(w->file);
  auto refused = WriteRunCalibration(config, meta, estimates, data / meta.run_id, data.path());
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().message.find("kappa: guaranteed_error nan") != std::string::npos);
  CHECK_FALSE(fs::exists(w->file));
}
