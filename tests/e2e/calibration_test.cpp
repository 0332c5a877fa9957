// A simulated run's calibration end to end: `standcal calibration RUN-DIR`
// writes calibration.yaml and registers the run; the calibration applied to
// the run's averaged readings gives the true specific force (from the
// simulator's truth and MODEL.md §8, independent_exact_model.hpp) within the
// bound its guaranteed errors predict plus σ for the averaging — also at the
// run's verification positions, which no estimate used.
#include <catch2/catch.hpp>

#include "cli_test_util.hpp"
#include "e2e_util.hpp"
#include "independent_exact_model.hpp"
#include "standcal/calibration/calibration_file.hpp"
#include "standcal/calibration/compensation.hpp"
#include "standcal/store/block_registry.hpp"
#include "standcal/store/run_store.hpp"

using namespace e2e;

TEST_CASE(
    "standcal calibration on a completed simulated run: calibration.yaml, the block history, and the true force within "
    "the bound") {
  const fs::path dir = TempDir("calibration");
  // With six verification positions (docs/calibration.md §8): the real
  // binary checks its calibration there and says so.
  const fs::path config = WriteConfig(dir, [](YAML::Node& c) { c["verify"]["positions"] = 6; });
  const fs::path data = dir / "data";
  const pid_t pid = Spawn({"run", "--config", config.string(), "--data-dir", data.string()}, dir / "run.log");
  const int rc = WaitExit(pid, 300);
  INFO(ReadFile(dir / "run.log"));
  REQUIRE(rc == 0);
  const fs::path run = RunDir(data);
  REQUIRE(!run.empty());
  const YAML::Node verification = YAML::LoadFile((run / "report.yaml").string())["verification"];
  REQUIRE(verification);
  CHECK(verification["pass"].as<bool>());
  CHECK(verification["points"].size() == 6);
  CHECK(ReadFile(dir / "run.log").find("Verification passed: every residual inside its bound.") != std::string::npos);

  // The completed run wrote calibration.yaml and registered itself; writing
  // it again from the store leaves the history as it is.
  CHECK(fs::exists(run / "calibration.yaml"));
  CHECK(ReadFile(dir / "run.log").find((data / "block_history.sqlite").string() + " (added)") != std::string::npos);
  REQUIRE(cli_test::RunStandcal("calibration " + run.string() + " > " + (dir / "cal1.txt").string()) == 0);
  CHECK(ReadFile(dir / "cal1.txt").find("(run unchanged)") != std::string::npos);
  REQUIRE(cli_test::RunStandcal("calibration " + run.string() + "/ > " + (dir / "cal2.txt").string()) == 0);
  CHECK(ReadFile(dir / "cal2.txt").find((data / "block_history.sqlite").string() + " (run unchanged)") !=
        std::string::npos);
  CHECK(cli_test::RunStandcal("calibration 2>/dev/null") == 2);
  CHECK(cli_test::RunStandcal("calibration " + (dir / "nothing").string() + " 2>/dev/null") == 1);

  const auto loaded = standcal::calibration::LoadCalibrationFile((run / "calibration.yaml").string());
  INFO(loaded.error);
  REQUIRE(loaded.ok());
  const standcal::calibration::Calibration& cal = *loaded.calibration;
  CHECK(cal.metadata.block_serial == "SIM-0001");
  CHECK(cal.metadata.g_model == 9.81);
  const double sigma = cal.metadata.sigma.value();

  auto registry = standcal::store::BlockRegistry::Open(data.string(), standcal::store::BlockRegistry::Mode::kReadOnly);
  REQUIRE(registry.ok());
  const auto runs = registry->Runs("SIM-0001");
  REQUIRE(runs.ok());
  REQUIRE(runs->size() == 1);
  CHECK(runs.value()[0].run_id == cal.metadata.run_id);

  const YAML::Node truth = YAML::LoadFile((run / "truth.yaml").string())["physical"];
  independent_model::Stand stand;
  stand.kappa = truth["kappa"].as<double>();
  stand.alpha_star = truth["alpha_star"].as<double>();
  stand.epsilon = truth["epsilon"].as<double>();
  stand.dalpha = truth["dalpha"].as<double>();
  stand.dbeta = truth["dbeta"].as<double>();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) stand.Q(r, c) = truth["Q"][r][c].as<double>();
    stand.vartheta(r) = truth["vartheta"][r].as<double>();
  }
  stand.g = truth["g"].as<double>();
  CHECK(truth["g_model"].as<double>() == cal.metadata.g_model);
  REQUIRE(YAML::LoadFile((run / "truth.yaml").string())["gamma_structure"].as<std::string>() == "lower");  // A1's frame

  auto store = standcal::store::RunStore::Open(run.string(), standcal::store::RunStore::Mode::kReadOnly);
  REQUIRE(store.ok());
  const auto positions = store->CompletedPositions();
  REQUIRE(positions.ok());
  REQUIRE(positions->size() > 10);
  double worst = 0;
  for (const auto& m : positions.value()) {
    const Eigen::Vector3d r(m.accel[0].kept.mean, m.accel[1].kept.mean, m.accel[2].kept.mean);
    const auto s = standcal::calibration::CompensateWithBound(cal, r);
    const Eigen::Vector3d expected =
        (cal.metadata.g_model / stand.g) *
        independent_model::TrueForce(stand, m.alpha.mean * M_PI / 180, m.beta.mean * M_PI / 180);
    const Eigen::Matrix3d& C = cal.compensation[s.signs];
    for (int p = 0; p < 3; ++p) {
      // The averaged reading is within σ·ĝ of the model per axis (what σ means).
      const double allowed = s.bound(p) + sigma * cal.metadata.g_model * C.row(p).cwiseAbs().sum();
      INFO("position " << m.index << " axis " << p + 1 << ": " << s.force(p) << " vs " << expected(p));
      CHECK(std::abs(s.force(p) - expected(p)) <= allowed);
      worst = std::max(worst, std::abs(s.force(p) - expected(p)) / allowed);
    }
  }
  WARN("largest |f - f_true| / (bound + sigma): " << worst);

  // standcal apply on the run's positions.csv (means in the block's unit).
  REQUIRE(cli_test::RunStandcal("apply --calibration " + (run / "calibration.yaml").string() + " --in " +
                                (run / "positions.csv").string() + " --out " + (dir / "compensated.csv").string() +
                                " 2>/dev/null") == 0);
  const std::string csv = ReadFile(dir / "compensated.csv");
  CHECK(csv.find(",f1,f2,f3,f1_bound,f2_bound,f3_bound\n") != std::string::npos);
  fs::remove_all(dir);
}
