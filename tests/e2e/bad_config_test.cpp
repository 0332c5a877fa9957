// Bad configurations (docs/reliability.md): every file in
// tests/bad_configs/ is refused by `standcal run` (and `standcal plan` for the
// files that concern the plan) with exit 2 and one message naming the file,
// the key and what is allowed; no run directory is created.
//
// Each NAME.yaml starts with `# expect: <text the message must contain>` and
// may have `# key: <key.path>` (the message must say key '<key.path>').
#include <catch2/catch.hpp>

#include "e2e_util.hpp"

using namespace e2e;

namespace {

struct BadConfig {
  fs::path file;
  std::string expect, key;
};

std::vector<BadConfig> LoadBadConfigs() {
  std::vector<BadConfig> out;
  for (const auto& e : fs::directory_iterator(fs::path(STANDCAL_SOURCE_DIR) / "tests" / "bad_configs")) {
    if (e.path().extension() != ".yaml") continue;
    BadConfig b{e.path(), "", ""};
    std::ifstream in(e.path());
    std::string line;
    while (std::getline(in, line) && line.rfind("#", 0) == 0) {
      if (line.rfind("# expect:", 0) == 0) b.expect = line.substr(9);
      if (line.rfind("# key:", 0) == 0) b.key = line.substr(6);
    }
    auto trim = [](std::string& s) {
      s.erase(0, s.find_first_not_of(' '));
      s.erase(s.find_last_not_of(' ') + 1);
    };
    trim(b.expect);
    trim(b.key);
    out.push_back(b);
  }
  std::sort(out.begin(), out.end(), [](const BadConfig& a, const BadConfig& b) { return a.file < b.file; });
  return out;
}

// Runs standcal with `args`, returns (exit code, everything it printed).
std::pair<int, std::string> Run(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = Spawn(args, log);
  const int code = WaitExit(pid, 60);
  return {code, ReadFile(log)};
}

// The keys that belong to the plan (`standcal plan` reads only these).
bool PlanKey(const std::string& key) {
  for (const char* k : {"grid", "mounting", "bounds", "convention"})
    if (key == k || key.rfind(std::string(k) + ".", 0) == 0) return true;
  return false;
}

}  // namespace

TEST_CASE("at least 30 bad configurations, each with its expected message", "[e2e][config]") {
  const auto configs = LoadBadConfigs();
  CHECK(configs.size() >= 30);
  for (const auto& b : configs) {
    INFO(b.file.filename().string());
    CHECK(!b.expect.empty());
    CHECK(!b.key.empty());
  }
}

TEST_CASE("standcal run refuses every bad configuration: exit 2, file, key and what is allowed, no run",
          "[e2e][config]") {
  const fs::path dir = TempDir("badconfig");
  for (const auto& b : LoadBadConfigs()) {
    const std::string name = b.file.filename().string();
    SECTION(name) {
      const fs::path data = dir / ("data-" + b.file.stem().string());
      const auto [code, out] = Run({"run", "--config", b.file.string(), "--data-dir", data.string()}, dir / "log");
      INFO(name << ":\n" << out);
      CHECK(code == 2);
      CHECK(out.find(b.file.string()) != std::string::npos);  // the file
      if (!b.key.empty()) CHECK(out.find("key '" + b.key + "'") != std::string::npos);
      CHECK(out.find(b.expect) != std::string::npos);
      // One message, not a cascade; nothing started.
      CHECK(std::count(out.begin(), out.end(), '\n') == 1);
      CHECK(!fs::exists(data));
    }
  }
  fs::remove_all(dir);
}

TEST_CASE("standcal plan refuses the bad plan configurations the same way", "[e2e][config]") {
  const fs::path dir = TempDir("badplan");
  int checked = 0;
  for (const auto& b : LoadBadConfigs()) {
    if (!PlanKey(b.key)) continue;
    ++checked;
    INFO(b.file.filename().string());
    const fs::path out_dir = dir / b.file.stem();
    const auto [code, out] = Run({"plan", "--config", b.file.string(), "--out", out_dir.string()}, dir / "log");
    INFO(out);
    CHECK(code == 2);
    CHECK(out.find(b.file.string()) != std::string::npos);
    CHECK(out.find("key '" + b.key + "'") != std::string::npos);
    CHECK(out.find(b.expect) != std::string::npos);
    CHECK(!fs::exists(out_dir / "plan.yaml"));
  }
  CHECK(checked >= 10);
  fs::remove_all(dir);
}
