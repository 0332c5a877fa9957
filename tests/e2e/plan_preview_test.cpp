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

TEST_CASE("standcal plan of several blocks: one shared plan and each block's plan, standcal run refuses the file",
          "[e2e][plan][blocks]") {
  const fs::path dir = TempDir("blocks");
  const fs::path config = WriteConfig(dir, [&](YAML::Node& c) {
    c["hardware"]["backend"] = "fake";
    c.remove("mounting");
    c["run"].remove("block_serial");
    const char* mountings[3] = {"[[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "[[0, 1, 0], [0, 0, 1], [1, 0, 0]]",
                                "[[0, 1, 0], [-1, 0, 0], [0, 0, 1]]"};
    YAML::Node sim_block = c["hardware"]["simulator"]["block"];
    c["hardware"]["simulator"].remove("block");
    for (int b = 0; b < 3; ++b) {
      YAML::Node entry;
      entry["serial"] = "SN-" + std::to_string(b + 1);
      entry["mounting"]["Q"] = YAML::Load(mountings[b]);
      c["blocks"].push_back(entry);
      YAML::Node simulated = YAML::Clone(sim_block);
      simulated["Q"] = YAML::Load(mountings[b]);
      c["hardware"]["simulator"]["blocks"].push_back(simulated);
    }
  });
  REQUIRE(Standcal({"plan", "--config", config.string(), "--out", (dir / "preview").string()}, dir / "log0") == 0);
  const std::string log = ReadFile(dir / "log0");
  INFO(log);
  const YAML::Node shared = YAML::LoadFile((dir / "preview" / "blocks.yaml").string());
  const size_t positions = shared["positions"].size();
  CHECK(positions > 0);
  REQUIRE(shared["blocks"].size() == 3);
  // One run of three blocks at most half of three single-block runs (identity,
  // axis permutation, 90° about z on the 10° grid).
  const double ratio = shared["bench_time"]["ratio_to_single_runs"].as<double>();
  CHECK(ratio > 0);
  CHECK(ratio <= 0.5);
  for (int b = 0; b < 3; ++b) {
    const std::string serial = "SN-" + std::to_string(b + 1);
    CHECK(shared["blocks"][b]["serial"].as<std::string>() == serial);
    // Each block's plan is on exactly the shared positions.
    const Positions own = PositionsOf(dir / "preview" / serial / "plan.yaml");
    CHECK(own.size() == positions);
    CHECK(fs::exists(dir / "preview" / serial / "admissible.svg"));
    CHECK(shared["blocks"][b]["worst_ratio_to_own_optimum"].as<double>() <= 1.0 + 0.1 + 1e-6);
  }
  CHECK_FALSE(fs::exists(dir / "preview" / "plan.yaml"));

  // A block's plan is a single-block run's plan: SN-2's mounting, alone, measuring SN-2/plan.yaml completes.
  const fs::path single_dir = dir / "single";
  fs::create_directories(single_dir);
  const fs::path single = WriteConfig(single_dir, [&](YAML::Node& c) {
    c["hardware"]["backend"] = "fake";
    c["mounting"]["Q"] = YAML::Load("[[0, 1, 0], [0, 0, 1], [1, 0, 0]]");
    c["hardware"]["simulator"]["block"]["Q"] = YAML::Load("[[0, 1, 0], [0, 0, 1], [1, 0, 0]]");
    c["run"]["block_serial"] = "SN-2";
    c["run"]["plan_file"] = (dir / "preview" / "SN-2" / "plan.yaml").string();
  });
  REQUIRE(Standcal({"run", "--config", single.string(), "--data-dir", (single_dir / "data").string()},
                   single_dir / "log") == 0);
  const std::string single_log = ReadFile(single_dir / "log");
  INFO(single_log);
  CHECK(single_log.find("18 of 18 estimates lie within their guaranteed bounds") != std::string::npos);
  CHECK(PositionsOf(RunDir(single_dir / "data") / "plan.yaml") == PositionsOf(dir / "preview" / "SN-2" / "plan.yaml"));

  // The run loop measures one block in this version: refused before anything is stored.
  CHECK(Standcal({"run", "--config", config.string(), "--data-dir", (dir / "data").string()}, dir / "log1") != 0);
  const std::string run_log = ReadFile(dir / "log1");
  INFO(run_log);
  CHECK(run_log.find("3 blocks are configured") != std::string::npos);
  bool any_run = false;
  if (fs::exists(dir / "data"))
    for (const auto& e : fs::directory_iterator(dir / "data"))
      if (fs::exists(e.path() / "run.sqlite")) any_run = true;
  CHECK_FALSE(any_run);
}
