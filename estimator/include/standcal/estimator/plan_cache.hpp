#pragma once
// Joint plans kept between runs, and the one way a run obtains a plan.
//
// A joint plan takes seconds (quick search) to minutes (thorough) to compute
// and depends on a handful of keys only. The cache keeps it in a directory,
// one file per key; a cached plan is used only once it is *proved* to belong
// to the configuration at hand:
//   1. the entry's key text equals the configuration's (PlanCacheKey), in full;
//   2. every entry position is a point of the configured grid;
//   3. every target's own optimum is computed again on the full grid (the
//      fast solver, dual-certified), and every target is re-solved (Clp,
//      dual-certified) on exactly the entry's positions' admissible
//      candidates and must be within (1 + tolerance)·(1 + 1e-6) of it —
//      the same test the last step of a computed joint plan passes
//      (ResolveOnPoints). The weights used are these re-solved ones.
// Anything else (no entry, another key, an unreadable file, a failed proof)
// means the plan is computed — and written to the first cache directory —
// and the reason is reported. So the tolerance is checked, never trusted.
// The visiting order is recomputed too (it depends on the key's speeds and
// accelerations only). What the entry keeps of the original search — lower
// bound, stages, pool sizes — is its record for the same key (JointReport
// says "cache <file>" in `source`); it is not proved again.
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "standcal/config/section.hpp"
#include "standcal/estimator/plan.hpp"

namespace standcal::estimator {

// The canonical text of everything a joint plan's positions and visiting
// order depend on: a format version, grid, mounting Q, bounds.v_max and
// u_max, convention, the solver options, the `plan:` keys of the joint
// search (joint, search, tolerance, milp_time_limit_s, pool_slack, restarts,
// local_search_iterations, exchange_time_limit_s) and the axes' speed and
// acceleration (plan.speed_deg_s, plan.accel_deg_s2). Doubles at 17
// significant digits. Not in it, because they change neither the positions
// nor their order: sigma, the envelope (bounds.scale_max, misalignment_max,
// bias_max), the per-position settle, block-settle and dwell times (the same
// at every position), and every `run:` key.
std::string PlanCacheKey(const PlanOptions& options);
// The part of the key the own optima depend on (grid, Q, bounds, convention, solver).
std::string OwnOptimaKey(const PlanOptions& options);
// FNV-1a (64 bits) of `key`, 16 hex digits: the entry's file name,
// `<hash>.yaml`. A collision is harmless: the whole key is compared.
std::string PlanCacheKeyHash(const std::string& key);

struct PlanCacheEntry {
  std::string key;
  std::vector<std::pair<int, int>> points;  // grid indices (alpha, beta), visiting order
  JointReport report;                       // the search's record (targets, union_* not kept)
  std::string computed_utc;
};
std::string PlanCacheEntryToYaml(const PlanCacheEntry& entry, const Plan& plan);
// Throws config::ConfigError naming the file and the key.
PlanCacheEntry PlanCacheEntryFromYaml(const config::Section& file);
// The entry of a computed joint plan (points from its positions).
PlanCacheEntry MakePlanCacheEntry(const Plan& plan);

// Steps 2–3 of the proof (the caller compared the keys): the joint plan of
// `options` on the entry's positions, or nullopt with the reason in *why.
// `own` is ComputeOwnOptima(options).
std::optional<Plan> ProvePlanFromEntry(const PlanOptions& options, const Plan& own, const PlanCacheEntry& entry,
                                       const std::string& source, std::string* why);

struct PlanCacheOptions {
  // Searched in order; a computed joint plan is written to the first. Empty: no cache.
  std::vector<std::string> dirs;
};

struct PlanProvenance {
  bool from_cache = false;  // a proved cache entry (else computed)
  std::string file;         // the entry used, or the one written
  std::string note;         // entries not used and why; a write that failed
  double wall_seconds = 0;  // to obtain the plan (own optima + proof, or the whole computation)
};

// Plans for one process: per (plan-relevant) key at most one computation or
// proof, the own optima shared between tolerances; joint plans through the
// cache. For the choice of dwell and tolerance: JointPlanAt(options, T) for
// each T, then ExpectedRunTime of its positions for each dwell (the plan does
// not depend on the per-position times, so they need no new plan).
class JointPlanner {
 public:
  explicit JointPlanner(PlanCacheOptions cache = {});
  // The plan of `options` as configured: a joint plan from memory, a proved
  // cache entry, or computed (and cached); a per-target plan computed.
  Plan Obtain(const PlanOptions& options, PlanProvenance* how = nullptr);
  // The joint plan of `options` at `tolerance` (plan.joint on).
  Plan JointPlanAt(const PlanOptions& options, double tolerance, PlanProvenance* how = nullptr);

 private:
  const Plan& OwnOptima(const PlanOptions& options);
  Plan FromCacheOrCompute(const PlanOptions& options, const std::string& key, PlanProvenance& how);
  PlanCacheOptions cache_;
  std::map<std::string, Plan> own_;    // by OwnOptimaKey
  std::map<std::string, Plan> joint_;  // by PlanCacheKey
};

}  // namespace standcal::estimator
