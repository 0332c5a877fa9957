#pragma once
// The run's own data, owned by the loop (run_loop.cpp) and passed to the
// steps that need it: the plan step's result (run_plan.hpp). What the steps
// share as services — devices, clock, store, status, commands — is the
// session (run_session.hpp).
#include <optional>
#include <string>
#include <vector>

#include "standcal/estimator/plan.hpp"
#include "standcal/planning/accuracy_choice.hpp"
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

}  // namespace standcal::run
