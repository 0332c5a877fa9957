// libFuzzer target: the configuration loaders.
//
// Random YAML text goes through config::Section::LoadString and then every
// component's loader: PlanOptions::FromYaml (top level: grid, mounting, bounds,
// convention, sigma, solver), TurntableOptions::FromYaml (`turntable`, with
// RegisterMap::FromYaml for `turntable.registers`), BlockOptions::FromYaml
// (`block`) and CheckOptions::FromYaml (`checks`), plus one typed Section
// accessor on each of the first top-level keys. config::ConfigError is the only exception a
// loader may throw (start-up errors for people); anything else — a yaml-cpp
// exception leaking out, std::bad_alloc, std::out_of_range, ... — aborts. A
// loader that returns must return options whose own Validate() accepts them.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz_check.hpp"
#include "standcal/checks/position_checks.hpp"
#include "standcal/config/section.hpp"
#include "standcal/drivers/modbus_turntable.hpp"
#include "standcal/drivers/register_map.hpp"
#include "standcal/drivers/serial_block.hpp"
#include "standcal/estimator/plan.hpp"

using standcal::config::ConfigError;
using standcal::config::Section;

namespace {

using fuzzcheck::Guarded;

// One typed accessor on one key, picked by `which` (most fail; none may fail
// other than with ConfigError). One per key keeps the target fast: exceptions
// are the expensive part.
void Accessor(const Section& s, const std::string& key, size_t which) {
  switch (which % 10) {
    case 0:
      Guarded("Number", [&] { s.Number(key, 1.0, -1e9, 1e9); });
      break;
    case 1:
      Guarded("Integer", [&] { s.Integer(key, 1, -1000000, 1000000); });
      break;
    case 2:
      Guarded("Integer(no default)", [&] { s.Integer(key); });
      break;
    case 3:
      Guarded("Boolean", [&] { s.Boolean(key, false); });
      break;
    case 4:
      Guarded("String", [&] { s.String(key); });
      break;
    case 5:
      Guarded("Choice", [&] { s.Choice(key, {"a", "b", "tcp"}, std::string("a")); });
      break;
    case 6:
      Guarded("Numbers", [&] { s.Numbers(key, 0); });
      break;
    case 7:
      Guarded("Numbers(3)", [&] { s.Numbers(key, 3, std::vector<double>{1, 2, 3}); });
      break;
    case 8:
      Guarded("NumberRows", [&] { s.NumberRows(key, 2, 2); });
      break;
    case 9:
      Guarded("Child", [&] {
        const Section c = s.Child(key);
        c.RejectUnknownKeys({"a", "b"});
        (void)c.Has("a");
      });
      break;
  }
}

// Work per input is bounded here. PlanOptions::FromYaml scans the grid for an
// admissible point per group (SignMargin, a few 3×3 products per point) for
// grids of up to 4 million points; with the default 1° grid (361×361) and
// bounds that admit nothing, one input cost ~130 000 × 3 evaluations (tenths
// of a second under ASan), and profiling showed that scan as the largest part
// of the target's time (1–3k exec/s). The harness lowers the scan limit to
// 10 000 points: grids up to that size (e.g. 5° steps) are scanned exactly as
// in production, larger ones take the same no-scan branch production takes
// above 4 million points. Both branches and the scan's error path stay
// reachable; only the number of loop iterations per input is bounded.
constexpr long kScanMaxPoints = 10'000;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<Section> roots;
  Guarded("LoadString", [&] { roots.push_back(Section::LoadString(text, "fuzz.yaml")); });
  if (roots.empty()) return 0;
  const Section& root = roots.front();

  // Each loader runs when its section is present (an absent section means
  // defaults, covered by the seeds and the unit tests); this keeps the target
  // fast enough for the 10-million-execution run.
  const bool map = root.IsDefined() && root.node().IsMap();
  auto has = [&](const char* key) { return map && root.node()[key].IsDefined(); };
  if (!map || has("grid") || has("mounting") || has("bounds") || has("convention") || has("sigma") || has("solver"))
    Guarded("PlanOptions", [&] {
      const auto o = standcal::estimator::PlanOptions::FromYaml(root, kScanMaxPoints);
      CHECK(o.Validate().ok());
    });
  if (has("turntable"))
    Guarded("TurntableOptions", [&] {
      const auto o = standcal::drivers::TurntableOptions::FromYaml(root.Child("turntable"));
      CHECK(o.Validate().ok());
      CHECK(o.registers.Validate().ok());
    });
  if (has("registers"))  // a bare register map, as `turntable.registers` holds
    Guarded("RegisterMap", [&] {
      const auto m = standcal::drivers::RegisterMap::FromYaml(root.Child("registers"));
      CHECK(m.Validate().ok());
    });
  if (has("block"))
    Guarded("BlockOptions", [&] {
      const auto o = standcal::drivers::BlockOptions::FromYaml(root.Child("block"));
      CHECK(o.Validate().ok());
    });
  if (has("checks"))
    Guarded("CheckOptions", [&] {
      const auto o = standcal::settings::CheckOptions::FromYaml(root.Child("checks"));
      CHECK(o.Validate().ok());
    });

  // The generic accessors on (at most 4 of) the top-level keys, one each; the
  // choice depends on the input so every accessor sees every kind of node.
  if (map) {
    size_t n = 0;
    Guarded("iterate", [&] {
      for (const auto& kv : root.node()) {
        if (n >= 4) break;
        if (!kv.first.IsScalar()) continue;
        const std::string& key = kv.first.Scalar();
        Accessor(root, key, key.size() + size + n++);
      }
    });
    Guarded("RejectUnknownKeys", [&] { root.RejectUnknownKeys({"grid", "turntable", "block", "checks"}); });
  }
  return 0;
}
