// A run's bench time: the per-position times a run predicts with, the record
// of what its attempts took (stand seconds, kept across a resume), the
// report's predicted-against-actual section, the lines printed before the
// first move, and the run's plan defaults.
#include <catch2/catch.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>

#include "daemon_test_util.hpp"
#include "standcal/planning/bench_time.hpp"
#include "standcal/report/bench_time_section.hpp"
#include "standcal/report/report.hpp"
#include "standcal/run/run.hpp"
#include "standcal/run/run_plan_source.hpp"

using namespace standcal;
using namespace standcal::settings;
using namespace standcal::planning;
using namespace standcal::report;
using namespace standcal::run;
using std::chrono::milliseconds;

namespace {

std::string ConfigText(const std::string& extra) {
  std::ifstream in(std::string(STANDCAL_SHIPPED_CONFIG_DIR) + "/demo.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  return text + extra;
}

estimator::Plan PlanWithPrediction() {
  estimator::Plan plan;
  plan.positions = {{0, 90, {}, {}}, {90, 90, {}, {}}, {180, 0, {}, {}}};
  estimator::MotionOptions m;
  m.settle_s = 2;
  m.dwell_s = 10;
  m.block_settle_s = 3;
  plan.run_time = estimator::ExpectedRunTime(plan.positions, m);
  estimator::JointReport j;
  j.union_positions = 7;
  j.union_run_time.total_s = 123.5;
  j.union_run_time.positions = 7;
  plan.joint = j;
  return plan;
}

}  // namespace

TEST_CASE("a run predicts with its own settle, block settle and dwell, the axes' limits stay the plan's") {
  RunOptions run;
  run.settle_time_s = 5;
  run.dwell_s = 60;
  run.block_settle_min_s = 30;
  run.block_settle_window_s = 5;
  estimator::MotionOptions plan_motion;
  plan_motion.speed_deg_s = {10, 15};
  const estimator::MotionOptions m = RunMotion(plan_motion, run);
  CHECK(m.settle_s == 5);
  CHECK(m.dwell_s == 60);
  CHECK(m.block_settle_s == 40);  // the minimum plus the two windows the settle test compares
  CHECK(m.speed_deg_s[1] == 15);
  run.block_settle_window_s = 0;
  CHECK(RunMotion(plan_motion, run).block_settle_s == 30);
  run.block_settle_min_s = 0;
  CHECK(RunMotion(plan_motion, run).block_settle_s == 0);

  const DaemonConfig example = LoadDaemonConfig(std::string(STANDCAL_SHIPPED_CONFIG_DIR) + "/standcal.example.yaml");
  CHECK(example.plan.motion.settle_s == example.run.settle_time_s);
  CHECK(example.plan.motion.dwell_s == example.run.dwell_s);
  CHECK(example.plan.motion.block_settle_s == example.run.block_settle_min_s + 2 * example.run.block_settle_window_s);
}

TEST_CASE("a run plans jointly with the quick search by default, plan.joint: false keeps the union") {
  const DaemonConfig demo = ParseDaemonConfig(ConfigText(""), "demo.yaml");
  CHECK(demo.plan.joint.joint);
  CHECK(demo.plan.joint.search == estimator::JointSearch::kQuick);
  CHECK(demo.plan.joint.tolerance == 0);
  const DaemonConfig union_plan = ParseDaemonConfig(ConfigText("plan: {joint: false}\n"), "demo.yaml");
  CHECK(!union_plan.plan.joint.joint);
  const DaemonConfig thorough = ParseDaemonConfig(ConfigText("plan: {search: thorough}\n"), "demo.yaml");
  CHECK(thorough.plan.joint.search == estimator::JointSearch::kThorough);
  CHECK(PlanCacheDir(demo, "/data") == "/data/plan-cache");
  const DaemonConfig elsewhere =
      ParseDaemonConfig(ConfigText("store: {plan_cache_dir: /var/cache/standcal}\n"), "demo.yaml");
  CHECK(PlanCacheDir(elsewhere, "/data") == "/var/cache/standcal");
}

TEST_CASE("BenchTimer: phases in stand seconds, the rest of the attempt, kept in the run directory and resumed") {
  daemon::testing::TempDir dir;
  CHECK(!LoadBenchTime(dir.path()).ok());
  const TimeBase sim(100.0);  // a simulator at time scale 100
  BenchTimer t = BenchTimer::Resume(dir.path());
  t.Add(BenchPhase::kMove, sim.ToStand(WallSeconds(0.03)));
  t.Add(BenchPhase::kSettle, sim.ToStand(WallSeconds(0.02)));
  t.Add(BenchPhase::kBlockSettle, sim.ToStand(WallSeconds(0.01)));
  t.Add(BenchPhase::kDwell, sim.ToStand(WallSeconds(0.1)));
  REQUIRE(t.EndAttempt(sim.ToStand(WallSeconds(0.17))).ok());
  const BenchTimeRecord& r = t.record();
  CHECK(r.moves_s == Approx(3.0));
  CHECK(r.settle_s == Approx(2.0));
  CHECK(r.block_settle_s == Approx(1.0));
  CHECK(r.dwell_s == Approx(10.0));
  CHECK(r.other_s == Approx(1.0));
  CHECK(r.total_s() == Approx(17.0));
  CHECK(r.attempts == 1);
  auto loaded = LoadBenchTime(dir.path());
  REQUIRE(loaded.ok());
  CHECK(loaded->total_s() == Approx(17.0));
  // A resumed run continues the record.
  BenchTimer again = BenchTimer::Resume(dir.path());
  again.Add(BenchPhase::kDwell, sim.ToStand(WallSeconds(0.1)));
  REQUIRE(again.EndAttempt(sim.ToStand(WallSeconds(0.1))).ok());
  CHECK(again.record().attempts == 2);
  CHECK(again.record().dwell_s == Approx(20.0));
  CHECK(LoadBenchTime(dir.path())->total_s() == Approx(27.0));
  std::ofstream(dir / "bench_time.yaml") << "attempts: [not a number\n";
  CHECK(!LoadBenchTime(dir.path()).ok());
}

TEST_CASE("report: predicted bench time against what the run took, in report.yaml and report.html") {
  daemon::testing::TempDir dir;
  const estimator::Plan plan = PlanWithPrediction();
  const TimeBase sim(1.0);
  BenchTimer t = BenchTimer::Resume(dir.path());
  t.Add(BenchPhase::kMove, sim.ToStand(WallSeconds(0.5)));
  t.Add(BenchPhase::kDwell, sim.ToStand(WallSeconds(1)));
  REQUIRE(t.EndAttempt(sim.ToStand(WallSeconds(1.6))).ok());
  ReportData data;
  data.bench_time = ReportBenchTimeOf(plan, dir.path());
  REQUIRE(data.bench_time.has_value());
  REQUIRE(data.bench_time->actual.has_value());
  CHECK(data.bench_time->predicted.total_s == Approx(plan.run_time->total_s));
  CHECK(data.bench_time->predicted.block_settle_s == Approx(9.0));
  CHECK(data.bench_time->predicted.count == 3);
  CHECK(data.bench_time->actual->total_s == Approx(1.6));
  CHECK(data.bench_time->actual->count == 1);
  const YAML::Node y = YAML::Load(ReportYaml(data));
  const YAML::Node b = y["bench_time"];
  REQUIRE(b.IsMap());
  CHECK(b["predicted"]["total_s"].as<double>() == Approx(plan.run_time->total_s));
  CHECK(b["predicted"]["block_settle_s"].as<double>() == Approx(9.0));
  CHECK(b["predicted"]["positions"].as<int>() == 3);
  CHECK(b["actual"]["moves_s"].as<double>() == Approx(0.5));
  CHECK(b["actual"]["other_s"].as<double>() == Approx(0.1));
  CHECK(b["actual"]["attempts"].as<int>() == 1);
  CHECK(b["actual_over_predicted"].as<double>() == Approx(1.6 / plan.run_time->total_s));
  CHECK(b["union_predicted_total_s"].as<double>() == 123.5);
  CHECK(y["checks"].IsMap());  // the existing keys stay
  const std::string html = ReportHtml(data);
  CHECK(html.find("<h2>Bench time</h2>") != std::string::npos);
  CHECK(html.find("predicted by the plan") != std::string::npos);
  CHECK(html.find("taken by the run") != std::string::npos);
  // Without a plan prediction there is no section.
  CHECK(!ReportBenchTimeOf(estimator::Plan{}, dir.path()).has_value());
  CHECK(ReportYaml(ReportData{}).find("bench_time") == std::string::npos);
}

TEST_CASE("the lines before the first move give the plan, its source and the predicted bench time with its breakdown") {
  const estimator::Plan plan = PlanWithPrediction();
  const auto lines = PlanAndBenchTimeLines(plan, "from the plan cache x.yaml");
  REQUIRE(lines.size() == 3);
  CHECK(lines[0].find("joint plan") != std::string::npos);
  CHECK(lines[0].find("3 positions") != std::string::npos);
  CHECK(lines[0].find("from the plan cache x.yaml") != std::string::npos);
  CHECK(lines[1].rfind("Predicted bench time: ", 0) == 0);
  for (const char* part : {"moves", "settle", "block settle 9.0 s", "dwell 30.0 s", "3 positions"}) {
    INFO(part);
    CHECK(lines[1].find(part) != std::string::npos);
  }
  CHECK(lines[2].find("7 positions") != std::string::npos);
}
