#pragma once
// The run's own data, owned by the loop (run_loop.cpp) and passed to the
// steps that need it: the plan step's result (run_plan.hpp) and what the run
// has done so far (RunProgress). What the steps
// share as services — devices, clock, store, status, commands — is the
// session (run_session.hpp).
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "standcal/estimator/plan.hpp"
#include "standcal/planning/accuracy_choice.hpp"
#include "standcal/planning/bench_time.hpp"
#include "standcal/run/run.hpp"
#include "standcal/store/run_store.hpp"

namespace standcal::run {

// What the plan step gives the run: the plan, how it was obtained, and the
// run's stored positions (the plan's, then the verification positions).
struct RunPlan {
  estimator::Plan plan;
  std::optional<planning::AccuracyChoice> accuracy;  // an accuracy-driven run's choice (accuracy_choice.hpp)
  std::string provenance;                            // where a new run's plan came from (run_plan_source.hpp)
  std::vector<store::PlannedPosition> planned;       // in the stored order
  std::string run_id;
  std::string run_dir;
  int positions_resumed = 0;  // already measured when this process started
};

// What the run has done so far; its summary is what ExecuteRun returns.
struct RunProgress {
  RunSummary summary;
  planning::BenchTimer bench;   // what the attempts took, stand seconds (bench_time.yaml)
  bool stopped = false;         // SafeStop ran: the run ends now
  bool report_current = false;  // the report files reflect the store as it is
  // Positions measured again for the consistency test: never suspects again (run_estimation.hpp).
  std::set<int> remeasured_for_consistency;
};

}  // namespace standcal::run
