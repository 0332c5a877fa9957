// The joint-plan cache (plan_cache.hpp): a cached plan is used only when
// proved to belong to the configuration; the key holds what the plan depends
// on and nothing else; the quick search; command-dependent defaults.
#include <unistd.h>
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>

#include "standcal/config/section.hpp"
#include "standcal/estimator/joint_plan.hpp"
#include "standcal/estimator/plan_cache.hpp"

using namespace standcal;
using namespace standcal::estimator;
namespace fs = std::filesystem;

namespace {

// The demo's bounds on a 10° grid with the run's defaults (quick search).
PlanOptions DemoOptions(double tolerance = 0.0) {
  PlanOptions o = PlanOptions::FromYaml(
      config::Section::LoadString(
          "grid: {alpha: [0, 360, 10], beta: [0, 360, 10]}\n"
          "bounds: {v_max: [0.005, 0.005, 0.005], u_max: {'12': 0.005, '13': 0.005, '23': 0.005}}\n"
          "sigma: 2.0e-5\n",
          "demo-10.yaml"),
      PlanOptions::kAdmissibilityScanMaxPoints, PlanDefaults::ForRun());
  o.joint.tolerance = tolerance;
  return o;
}

struct TempCache {
  fs::path dir;
  TempCache() {
    std::random_device rd;
    dir = fs::temp_directory_path() /
          ("standcal-plan-cache-test-" + std::to_string(getpid()) + "-" + std::to_string(rd()));
    fs::remove_all(dir);
  }
  ~TempCache() { fs::remove_all(dir); }
  PlanCacheOptions options() const { return {{dir.string()}}; }
  fs::path EntryFor(const PlanOptions& o) const { return dir / (PlanCacheKeyHash(PlanCacheKey(o)) + ".yaml"); }
};

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}
void Write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

std::vector<std::pair<double, double>> Angles(const Plan& p) {
  std::vector<std::pair<double, double>> out;
  for (const auto& x : p.positions) out.push_back({x.alpha_deg, x.beta_deg});
  return out;
}

// One computed plan per process (ctest runs each case in its own process),
// with its cache entry's text.
struct Computed {
  PlanOptions options = DemoOptions();
  Plan plan;
  std::string entry;
};
const Computed& ComputedOnce() {
  static const Computed c = [] {
    Computed x;
    TempCache cache;
    PlanProvenance how;
    x.plan = JointPlanner(cache.options()).Obtain(x.options, &how);
    x.entry = Read(cache.EntryFor(x.options));
    return x;
  }();
  return c;
}

}  // namespace

TEST_CASE("a computed joint plan is cached, and a new planner proves and uses it", "[long]") {
  TempCache cache;
  const PlanOptions o = DemoOptions();
  PlanProvenance first, second;
  const Plan computed = JointPlanner(cache.options()).Obtain(o, &first);
  REQUIRE(computed.summary.ok);
  CHECK(!first.from_cache);
  CHECK(first.file == cache.EntryFor(o).string());
  REQUIRE(fs::exists(cache.EntryFor(o)));
  CHECK(computed.joint->source == "computed");
  const Plan cached = JointPlanner(cache.options()).Obtain(o, &second);
  REQUIRE(cached.summary.ok);
  CHECK(second.from_cache);
  CHECK(second.file == cache.EntryFor(o).string());
  CHECK(cached.joint->source == "cache " + cache.EntryFor(o).string());
  CHECK(Angles(cached) == Angles(computed));
  REQUIRE(cached.targets.size() == computed.targets.size());
  for (size_t k = 0; k < cached.targets.size(); ++k) {
    INFO(cached.targets[k].target.name);
    CHECK(cached.targets[k].status == SolveStatus::kOptimal);
    CHECK(cached.targets[k].guaranteed_error == Approx(computed.targets[k].guaranteed_error).epsilon(1e-12));
    CHECK(cached.joint->targets[k].ratio <= 1 + 1e-6 + 1e-9);
  }
  CHECK(cached.run_time->total_s == Approx(computed.run_time->total_s).epsilon(1e-12));
  CHECK(cached.joint->union_positions == computed.joint->union_positions);
  CHECK(cached.joint->lower_bound == computed.joint->lower_bound);
}

TEST_CASE("a cached plan that does not keep every target within tolerance is refused and the plan computed", "[long]") {
  const Computed& c = ComputedOnce();
  REQUIRE(c.plan.summary.ok);
  TempCache cache;
  fs::create_directories(cache.dir);
  // Drop the first position from the entry: the computed set is minimal, so
  // some target then misses its optimum.
  const std::regex first_position(R"(positions:\n  - \{[^}]*\}\n)");
  const std::string damaged =
      std::regex_replace(c.entry, first_position, "positions:\n", std::regex_constants::format_first_only);
  REQUIRE(damaged != c.entry);
  Write(cache.EntryFor(c.options), damaged);
  PlanProvenance how;
  const Plan plan = JointPlanner(cache.options()).Obtain(c.options, &how);
  REQUIRE(plan.summary.ok);
  CHECK(!how.from_cache);
  CHECK(how.note.find("not within tolerance") != std::string::npos);
  CHECK(Angles(plan) == Angles(c.plan));
  // The refused entry was replaced by the computed plan's.
  PlanProvenance again;
  JointPlanner(cache.options()).Obtain(c.options, &again);
  CHECK(again.from_cache);
}

TEST_CASE("the tolerance is checked, not trusted: a plan made for 5 % is refused at tolerance 0", "[long]") {
  const Computed& zero = ComputedOnce();
  TempCache cache;
  PlanOptions loose = DemoOptions(0.05);
  loose.joint.exchange_time_limit_s = 2;  // a 10° grid: the exchange finds its sets within a second
  const Plan p5 = JointPlanner(cache.options()).Obtain(loose, nullptr);
  REQUIRE(p5.summary.ok);
  REQUIRE(p5.positions.size() < zero.plan.positions.size());
  // The 5 % entry, relabelled with the tolerance-0 key (as if written for it).
  std::string entry = Read(cache.EntryFor(loose));
  const PlanCacheEntry parsed = PlanCacheEntryFromYaml(config::Section::LoadString(entry, "entry.yaml"));
  PlanCacheEntry forged = parsed;
  forged.key = PlanCacheKey(zero.options);
  Write(cache.EntryFor(zero.options), PlanCacheEntryToYaml(forged, p5));
  PlanProvenance how;
  const Plan plan = JointPlanner(cache.options()).Obtain(zero.options, &how);
  REQUIRE(plan.summary.ok);
  CHECK(!how.from_cache);
  CHECK(how.note.find("not within tolerance 0") != std::string::npos);
  CHECK(plan.positions.size() == zero.plan.positions.size());
}

TEST_CASE("cache entries for another key, unreadable ones and positions off the grid are not used", "[long]") {
  const Computed& c = ComputedOnce();
  const std::string hash_file = PlanCacheKeyHash(PlanCacheKey(c.options)) + ".yaml";
  struct Case {
    const char* what;
    std::string text;
    const char* note;
  };
  std::string other_key = c.entry;
  other_key.replace(other_key.find("restarts 20"), 11, "restarts 21");
  std::string off_grid = std::regex_replace(c.entry, std::regex("alpha_index: [0-9]+"), "alpha_index: 999",
                                            std::regex_constants::format_first_only);
  for (const Case& k :
       {Case{"another key", other_key, "made for another configuration"},
        Case{"garbage", "not: [a, plan", "unreadable"}, Case{"off the grid", off_grid, "not a grid point"}}) {
    INFO(k.what);
    TempCache cache;
    fs::create_directories(cache.dir);
    Write(cache.dir / hash_file, k.text);
    PlanProvenance how;
    const Plan plan = JointPlanner(cache.options()).Obtain(c.options, &how);
    REQUIRE(plan.summary.ok);
    CHECK(!how.from_cache);
    CHECK(how.note.find(k.note) != std::string::npos);
    CHECK(Angles(plan) == Angles(c.plan));
  }
}

TEST_CASE("the cache key holds what the plan depends on, and not sigma, the envelope or per-position times") {
  const PlanOptions o = DemoOptions();
  const std::string key = PlanCacheKey(o);
  auto changed = [&](auto edit) {
    PlanOptions x = o;
    edit(x);
    return PlanCacheKey(x) != key;
  };
  CHECK(changed([](PlanOptions& x) { x.grid.alpha.step_deg = 5; }));
  CHECK(changed([](PlanOptions& x) { x.Q = MountingFromAngles(0.1, 0, 0); }));
  CHECK(changed([](PlanOptions& x) { x.bounds.v_max(2) = 0.006; }));
  CHECK(changed([](PlanOptions& x) { x.bounds.u13 = 0.004; }));
  CHECK(changed([](PlanOptions& x) { x.convention = Convention::kA2; }));
  CHECK(changed([](PlanOptions& x) { x.solver.support_threshold = 1e-8; }));
  CHECK(changed([](PlanOptions& x) { x.joint.tolerance = 0.05; }));
  CHECK(changed([](PlanOptions& x) { x.joint.search = JointSearch::kThorough; }));
  CHECK(changed([](PlanOptions& x) { x.joint.restarts = 21; }));
  CHECK(changed([](PlanOptions& x) { x.joint.milp_time_limit_s = 5; }));
  CHECK(changed([](PlanOptions& x) { x.motion.speed_deg_s[0] = 10; }));
  CHECK(changed([](PlanOptions& x) { x.motion.accel_deg_s2[1] = 10; }));
  CHECK(!changed([](PlanOptions& x) { x.sigma = 1e-6; }));
  CHECK(!changed([](PlanOptions& x) { x.envelope.scale_max = 0.02; }));
  CHECK(!changed([](PlanOptions& x) { x.envelope.bias_max = 0.02; }));
  CHECK(!changed([](PlanOptions& x) { x.motion.dwell_s = 60; }));
  CHECK(!changed([](PlanOptions& x) { x.motion.settle_s = 5; }));
  CHECK(!changed([](PlanOptions& x) { x.motion.block_settle_s = 40; }));
  CHECK(PlanCacheKeyHash(key).size() == 16);
  CHECK(PlanCacheKeyHash(key) != PlanCacheKeyHash(PlanCacheKey(DemoOptions(0.05))));
}

TEST_CASE("JointPlanner: one computation per key in a process, other per-position times only retime the plan") {
  TempCache cache;
  JointPlanner planner(cache.options());
  PlanOptions o = DemoOptions();
  PlanProvenance a, b;
  const Plan first = planner.JointPlanAt(o, 0.0, &a);
  REQUIRE(first.summary.ok);
  o.motion.dwell_s = 30;
  o.motion.block_settle_s = 7;
  const Plan second = planner.JointPlanAt(o, 0.0, &b);
  CHECK(b.note == "already obtained in this process");
  CHECK(Angles(second) == Angles(first));
  const RunTime& r = *second.run_time;
  CHECK(r.moves_s == first.run_time->moves_s);
  CHECK(r.dwell_s == Approx(30.0 * r.positions));
  CHECK(r.block_settle_s == Approx(7.0 * r.positions));
  CHECK(r.total_s == Approx(r.moves_s + r.positions * (o.motion.settle_s + 7 + 30)));
  const RunTime& u = second.joint->union_run_time;
  CHECK(u.total_s == Approx(u.moves_s + u.positions * (o.motion.settle_s + 7 + 30)));
}

TEST_CASE("quick search at tolerance 0: every target at its own optimum on a minimal set, bound over the pool",
          "[long]") {
  const Plan& plan = ComputedOnce().plan;
  REQUIRE(plan.summary.ok);
  REQUIRE(plan.joint.has_value());
  CHECK(plan.options.joint.search == JointSearch::kQuick);
  CHECK(plan.joint->restarts == 20);
  CHECK(!plan.joint->pool_exact);
  CHECK(plan.joint->milp_status.find("reweighted") != std::string::npos);
  CHECK(plan.joint->LowerBoundScope() !=
        std::string("whole grid (tolerance 0: the MILP's targets keep their whole tight sets)"));
  for (const auto& t : plan.joint->targets) CHECK(t.ratio <= 1 + 1e-6 + 1e-9);
  CHECK(int(plan.positions.size()) < plan.joint->union_positions);
  // Minimal: without any one position some target misses its optimum.
  const AdmissibleSet set = BuildAdmissibleSet(plan.options.grid, plan.options.Q, plan.options.bounds);
  std::vector<TargetSolution> own;
  for (size_t k = 0; k < plan.targets.size(); ++k) {
    TargetSolution s = plan.targets[k];
    s.guaranteed_error = plan.joint->targets[k].own_optimum;
    own.push_back(s);
  }
  for (size_t drop = 0; drop < plan.positions.size(); ++drop) {
    std::vector<std::pair<int, int>> points;
    for (size_t i = 0; i < plan.positions.size(); ++i)
      if (i != drop)
        points.push_back(
            {int(std::lround(plan.positions[i].alpha_deg / 10)), int(std::lround(plan.positions[i].beta_deg / 10))});
    std::vector<TargetSolution> out;
    INFO("without position " << drop);
    CHECK(!ResolveOnPoints(set, own, points, 0.0, plan.options.solver, out).empty());
  }
}

TEST_CASE("plan defaults depend on the command, plan.search and explicit keys override them") {
  auto load = [](const char* text, PlanDefaults d) {
    return PlanOptions::FromYaml(config::Section::LoadString(text, "p.yaml"), PlanOptions::kAdmissibilityScanMaxPoints,
                                 d);
  };
  const PlanOptions plan_cmd = load("convention: A1\n", PlanDefaults::ForPlanCommand());
  CHECK(!plan_cmd.joint.joint);
  CHECK(plan_cmd.joint.search == JointSearch::kThorough);
  CHECK(plan_cmd.joint.restarts == 100);
  CHECK(plan_cmd.joint.local_search_iterations == 40000);
  CHECK(plan_cmd.joint.exchange_time_limit_s == 60);
  const PlanOptions run = load("convention: A1\n", PlanDefaults::ForRun());
  CHECK(run.joint.joint);
  CHECK(run.joint.search == JointSearch::kQuick);
  CHECK(run.joint.restarts == 20);
  CHECK(run.joint.local_search_iterations == 0);
  CHECK(run.joint.exchange_max_moves == 100);  // the quick search stops by moves, the time limit is a backstop
  CHECK(run.joint.exchange_time_limit_s == 60);
  CHECK(!load("plan: {joint: false}\n", PlanDefaults::ForRun()).joint.joint);
  const PlanOptions thorough_run = load("plan: {search: thorough}\n", PlanDefaults::ForRun());
  CHECK(thorough_run.joint.joint);
  CHECK(thorough_run.joint.restarts == 100);
  const PlanOptions quick_more = load("plan: {search: quick, restarts: 50}\n", PlanDefaults::ForPlanCommand());
  CHECK(quick_more.joint.search == JointSearch::kQuick);
  CHECK(quick_more.joint.restarts == 50);
  CHECK(quick_more.joint.local_search_iterations == 0);
  try {
    load("plan: {search: fast}\n", PlanDefaults::ForRun());
    FAIL("plan.search: fast accepted");
  } catch (const config::ConfigError& e) {
    CHECK(std::string(e.what()).find("plan.search") != std::string::npos);
    CHECK(std::string(e.what()).find("quick") != std::string::npos);
  }
}

TEST_CASE("the predicted run time includes the block settle, and plan.yaml keeps it", "[long]") {
  MotionOptions m;
  m.settle_s = 2;
  m.dwell_s = 10;
  m.block_settle_s = 5;
  const RunTime r = ExpectedRunTime(std::vector<std::pair<double, double>>{{0, 90}, {90, 90}}, m);
  CHECK(r.block_settle_s == 10);
  CHECK(r.total_s == Approx(r.moves_s + 2 * (2 + 5 + 10)));
  Plan plan = ComputedOnce().plan;
  plan.run_time = r;
  const std::string text = PlanToYaml(plan);
  CHECK(text.find("block_settle_s: 10") != std::string::npos);
  CHECK(text.find("search: quick") != std::string::npos);
  const Plan back = PlanFromYaml(config::Section::LoadString(text, "plan.yaml"), plan.options);
  REQUIRE(back.run_time.has_value());
  CHECK(back.run_time->block_settle_s == 10);
  CHECK(back.run_time->total_s == Approx(r.total_s));
}
