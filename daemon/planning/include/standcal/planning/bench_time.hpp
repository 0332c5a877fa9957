#pragma once
// A run's bench time: what its plan predicts (before the first move) and
// what the attempts took (BenchTimer, kept in the run directory's
// bench_time.yaml after every attempt, so a resumed run adds to it and
// `standcal report` finds it). Times are stand seconds: the stand's own
// clock, which for the simulator runs hardware.simulator.time_scale × faster
// than the wall.
#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "standcal/common/clock.hpp"
#include "standcal/common/result.hpp"
#include "standcal/estimator/motion.hpp"
#include "standcal/estimator/plan.hpp"
#include "standcal/store/run_store.hpp"

namespace standcal::planning {

// What the run's attempts took, stand seconds. `other_s`: the rest of each
// attempt (checks, storing, host time between the phases).
struct BenchTimeRecord {
  double moves_s = 0, settle_s = 0, block_settle_s = 0, dwell_s = 0, other_s = 0;
  int attempts = 0;
  double total_s() const { return moves_s + settle_s + block_settle_s + dwell_s + other_s; }
  // An accuracy-driven run: the stand seconds its noise characterisation
  // recorded before the run was created (accuracy.characterisation_s, from the
  // run directory's accuracy.yaml); 0 otherwise. Not in total_s (the attempts').
  double characterisation_s = 0;
  double total_with_characterisation_s() const { return total_s() + characterisation_s; }
};

enum class BenchPhase { kMove, kSettle, kBlockSettle, kDwell };

class BenchTimer {
 public:
  BenchTimer() = default;
  // Continues `run_dir`'s record if there is a readable one; the
  // characterisation's time from the run directory's accuracy.yaml, if any.
  static BenchTimer Resume(const std::string& run_dir);
  // Stand time spent in a phase of the current attempt.
  void Add(BenchPhase phase, StandSeconds spent);
  // A whole attempt ended (its stand time, phases included); written to the run directory.
  [[nodiscard]] Status EndAttempt(StandSeconds spent);
  const BenchTimeRecord& record() const { return record_; }

 private:
  std::string file_;
  double phases_in_attempt_s_ = 0;  // stand seconds
  BenchTimeRecord record_;
};

// The run directory's record; an error when there is none (a run from before
// the record was kept) or it is unreadable.
Result<BenchTimeRecord> LoadBenchTime(const std::string& run_dir);

// The plan with its prediction (run_time) extended to the run's whole stored
// sequence: the verification positions after the plan's (planned[i] for i ≥
// the plan's positions) are moved to, settled, and dwelt at like the others.
// The plan itself when there are none or it has no prediction.
estimator::Plan PlanTimedWithVerification(const estimator::Plan& plan,
                                          const std::vector<store::PlannedPosition>& planned,
                                          const estimator::MotionOptions& motion);

// What was planned, in a few words: "joint plan (plan.search quick), 27
// positions, every target at its own optimum", "the union of the per-target
// plans", or where a loaded plan came from.
std::string PlanKind(const estimator::Plan& plan);

// Lines printed before the first move: the plan (kind, positions, where it
// came from) and its predicted bench time with the breakdown; for a joint
// plan also the per-target union's prediction at the same errors.
std::vector<std::string> PlanAndBenchTimeLines(const estimator::Plan& plan, const std::string& provenance);

}  // namespace standcal::planning
