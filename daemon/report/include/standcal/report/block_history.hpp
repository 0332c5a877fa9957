#pragma once
// A block's calibrations over time (`standcal history`): the registered runs
// of one block, oldest first, each compared with every earlier one. Two runs
// whose estimates of a block parameter differ by more than the sum of their
// bounds cannot both be right about the same block: either the block changed
// between them, or σ was too small (a bound did not hold). Such pairs are
// flagged with the parameters that disagree.
//
// Compared: the block's parameters only (scale factors, misalignments,
// biases) — the mounting angles change whenever the block is remounted and
// the stand errors belong to the stand. Misalignments are compared only
// between runs of the same convention (A1's Γ21 is twice A2's for the same
// block); scale factors and biases only between runs with the same ĝ and
// reading unit (they are relative to ĝ). Each parameter is tested with its
// guaranteed interval (|Δ| > e₁ + e₂) and, when both runs have one, its
// a-posteriori interval (|Δc| > h₁ + h₂); either proves a disagreement.
#include <string>
#include <vector>

#include "standcal/store/block_registry.hpp"

namespace standcal::report {

struct ParameterDisagreement {
  std::string name;
  double difference = 0;      // later − earlier estimate (or a-posteriori centre)
  double allowed = 0;         // the sum of the two bounds it exceeds
  bool a_posteriori = false;  // found with the a-posteriori intervals
};

struct RunDisagreement {
  int earlier = 0;  // 0-based index of the earlier run in BlockHistory::rows
  std::vector<ParameterDisagreement> parameters;
};

struct HistoryRow {
  store::RegisteredRun run;
  std::vector<RunDisagreement> disagreements;  // with earlier runs
  std::vector<std::string> notes;              // parameters not compared, and why
  bool flagged() const { return !disagreements.empty(); }
};

struct BlockHistory {
  std::string block_serial;
  std::vector<HistoryRow> rows;  // oldest first
  int FlaggedRuns() const;
};

inline constexpr const char* kDisagreementMeaning = "the block changed, or σ was too small";

// `runs` oldest first (BlockRegistry::Runs).
BlockHistory AnalyseBlockHistory(const std::string& block_serial, std::vector<store::RegisteredRun> runs);

// One row per run (estimates ± guaranteed errors of the block's parameters),
// then the flagged pairs with their parameters.
std::string HistoryTable(const BlockHistory& history);
// Everything, as one JSON document (every registered parameter of every run).
std::string HistoryJson(const BlockHistory& history);
// Every registered parameter over time with its bounds, one panel each;
// flagged runs in red.
std::string HistorySvg(const BlockHistory& history);

}  // namespace standcal::report
