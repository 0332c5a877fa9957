// One plan for preview and run (docs/daemon.md §6, Plan): `standcal plan
// --config FILE` computes the plan `standcal run --config FILE` measures —
// the run's defaults and its plan cache — and `--union` the per-target union.
#include <catch2/catch.hpp>

#include <set>

#include "e2e_util.hpp"

using namespace e2e;

namespace {

using Positions = std::set<std::pair<double, double>>;

Positions PositionsOf(const fs::path& plan_yaml) {
  Positions out;
  for (const auto& p : YAML::LoadFile(plan_yaml.string())["positions"])
    out.insert({p["alpha"].as<double>(), p["beta"].as<double>()});
  return out;
}

int Standcal(const std::vector<std::string>& args, const fs::path& log) { return WaitExit(Spawn(args, log), 300); }

}  // namespace

TEST_CASE("standcal plan previews the plan standcal run measures, --union the per-target union", "[e2e][plan]") {
  const fs::path dir = TempDir("preview");
  // Its own plan cache, so that the first plan is computed and the run's is the cached one.
  const fs::path config = WriteConfig(dir, [&](YAML::Node& c) {
    c["hardware"]["backend"] = "fake";
    c["store"]["plan_cache_dir"] = (dir / "cache").string();
  });
  REQUIRE(Standcal({"plan", "--config", config.string(), "--out", (dir / "preview").string()}, dir / "log0") == 0);
  const std::string preview_log = ReadFile(dir / "log0");
  INFO(preview_log);
  CHECK(preview_log.find("The plan `standcal run --config " + config.string() + "` measures: a joint plan") !=
        std::string::npos);
  CHECK(preview_log.find("cached in " + (dir / "cache").string()) != std::string::npos);
  const Positions preview = PositionsOf(dir / "preview" / "plan.yaml");

  REQUIRE(Standcal({"run", "--config", config.string(), "--data-dir", (dir / "data").string()}, dir / "log1") == 0);
  const std::string run_log = ReadFile(dir / "log1");
  INFO(run_log);
  CHECK(run_log.find("from the plan cache " + (dir / "cache").string()) != std::string::npos);
  const Positions measured = PositionsOf(RunDir(dir / "data") / "plan.yaml");
  CHECK(measured == preview);

  REQUIRE(Standcal({"plan", "--union", "--config", config.string(), "--out", (dir / "union").string()}, dir / "log2") ==
          0);
  CHECK(ReadFile(dir / "log2").find("The per-target plans' union (--union") != std::string::npos);
  const Positions united = PositionsOf(dir / "union" / "plan.yaml");
  CHECK(united.size() > preview.size());
  // Every joint position serves every target; the union is what the targets' own plans need.
  CHECK(YAML::LoadFile((dir / "union" / "plan.yaml").string())["joint"].IsDefined() == false);

  REQUIRE(Standcal({"plan", "--help"}, dir / "log3") == 0);
  CHECK(ReadFile(dir / "log3").find("--union") != std::string::npos);
}
