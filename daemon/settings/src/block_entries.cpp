#include "standcal/settings/block_entries.hpp"

#include <fmt/format.h>

#include <set>

namespace standcal::settings {

namespace {
// A copy of a device section, or an empty node when it is absent (yaml-cpp's
// Node assignment refuses the invalid node a missing key gives).
YAML::Node DeviceSection(const config::Section& s) {
  return s.node().IsDefined() ? YAML::Clone(s.node()) : YAML::Node();
}
}  // namespace

bool HasBlocksList(const config::Section& root) { return root.Has("blocks"); }

std::vector<BlockPlanEntry> ReadBlockEntries(const config::Section& root, const estimator::PlanOptions& shared,
                                             const std::string& default_serial) {
  std::vector<BlockPlanEntry> out;
  if (!HasBlocksList(root)) {
    BlockPlanEntry e;
    e.serial = default_serial;
    e.key = "block";
    e.plan = shared;
    e.device = DeviceSection(root.Child("block"));
    out.push_back(std::move(e));
    return out;
  }
  const YAML::Node list = root.node()["blocks"];
  const std::string allowed = fmt::format(
      "a list of 1 to {} blocks, each {{serial: S, mounting: {{Q: [[..], [..], [..]]}}, block: {{device section}}, "
      "bounds: {{u_max, scale_max, misalignment_max, bias_max}} (optional)}}",
      kMaxBlocks);
  if (!list.IsSequence() || list.size() < 1 || list.size() > size_t(kMaxBlocks)) root.Fail("blocks", allowed);
  for (const char* single : {"mounting", "block"})
    if (root.Has(single))
      root.Fail(single, std::string("must not be given together with blocks: each blocks entry has its own `") +
                            single + "` (a file without blocks: describes one block with the top-level keys)");
  if (root.Child("run").Has("block_serial"))
    root.Child("run").Fail("block_serial",
                           "must not be given together with blocks: each blocks entry has its own `serial`");
  std::set<std::string> serials;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string key = fmt::format("blocks[{}]", i + 1);
    const config::Section entry(root.file(), key, list[i]);
    if (!list[i].IsMap()) root.Fail(key, allowed);
    entry.RejectUnknownKeys({"serial", "mounting", "block", "bounds"});
    BlockPlanEntry e;
    e.key = key;
    e.serial = entry.String("serial");
    if (e.serial.empty() || e.serial.find_first_of("/\\\n") != std::string::npos || e.serial == "." || e.serial == "..")
      entry.Fail("serial",
                 "the block's serial number: not empty, without '/', '\\' or a line break "
                 "(it names the block's output folder and history)");
    if (!serials.insert(e.serial).second)
      entry.Fail("serial", "\"" + e.serial + "\" is already the serial of another block: each block needs its own");
    e.plan = estimator::PlanOptions::ForBlock(shared, entry);
    e.device = DeviceSection(entry.Child("block"));
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace standcal::settings
