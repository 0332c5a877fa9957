#pragma once
// The blocks on the fixture (docs/configuration.md, "Several blocks"): a
// top-level `blocks:` list of 1 to kMaxBlocks entries, each with its serial
// number, its nominal mounting, its device section and optionally its own
// bounds. The stand, and so its errors (κ, Δα − α*, ε), is shared; every
// block has its own 15 parameters (MODEL.md §3 with its own Q).
//
// A file without `blocks:` describes one block the way it always has: the
// top-level `mounting:`, `block:` and `run.block_serial`. It is read as a
// list of one, so the rest of the daemon sees one shape.
#include <string>
#include <vector>

#include "standcal/config/section.hpp"
#include "standcal/estimator/multi_block_plan.hpp"
#include "standcal/estimator/plan.hpp"

namespace standcal::settings {

// The fixture holds at most estimator::kMaxBlocks blocks (multi_block_plan.hpp).
inline constexpr int kMaxBlocks = estimator::kMaxBlocks;

// What the plan needs of one block: its serial and its plan options (the
// run's grid, σ, solver and plan with this block's mounting and bounds).
struct BlockPlanEntry {
  std::string serial;
  std::string key;  // where it was configured, for messages: "blocks[2]", or "block" for a file without `blocks:`
  estimator::PlanOptions plan;
  YAML::Node device;  // the entry's `block:` device section as written (the top-level `block:` without `blocks:`)
};

// Reads `blocks:` from `root`, or the single block of a file without it.
// `shared`: the plan options read from the top level (PlanOptions::FromYaml),
// whose mounting is the single block's. With `blocks:` the top-level
// `mounting:`, `block:` and `run.block_serial` are refused (each entry has
// its own), and serial numbers must be distinct (each block has its own
// history and output folder). Throws config::ConfigError naming file and key.
std::vector<BlockPlanEntry> ReadBlockEntries(const config::Section& root, const estimator::PlanOptions& shared,
                                             const std::string& default_serial);

// True when the file lists its blocks under `blocks:`.
bool HasBlocksList(const config::Section& root);

}  // namespace standcal::settings
