#pragma once
// `standcal plan` of several blocks (cli_plan_blocks.cpp).
#include <string>
#include <vector>

#include "standcal/settings/block_entries.hpp"

namespace standcal::cli {

// The shared plan of `entries` (two or more) into `out_dir` (created). Exit code.
int PlanSeveralBlocks(const std::vector<settings::BlockPlanEntry>& entries, const std::string& out_dir);

}  // namespace standcal::cli
