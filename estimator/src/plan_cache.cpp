// The joint-plan cache and its proof: see plan_cache.hpp.
#include "standcal/estimator/plan_cache.hpp"

#include <yaml-cpp/yaml.h>

#include <fmt/format.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <sstream>

#include "standcal/common/atomic_file.hpp"
#include "standcal/estimator/joint_plan.hpp"

namespace standcal::estimator {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Bumped whenever the search or the entry format changes meaning.
constexpr int kFormat = 2;  // 2: the quick search's tolerance > 0 path and plan.exchange_max_moves

std::string Num(double v) { return fmt::format("{:.17g}", v); }

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

int IndexOf(const GridAxis& axis, double deg) { return int(std::llround((deg - axis.start_deg) / axis.step_deg)); }

}  // namespace

std::string OwnOptimaKey(const PlanOptions& o) {
  std::ostringstream k;
  k << "grid.alpha: " << Num(o.grid.alpha.start_deg) << " " << Num(o.grid.alpha.stop_deg) << " "
    << Num(o.grid.alpha.step_deg) << "\n";
  k << "grid.beta: " << Num(o.grid.beta.start_deg) << " " << Num(o.grid.beta.stop_deg) << " "
    << Num(o.grid.beta.step_deg) << "\n";
  k << "mounting.Q:";
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) k << " " << Num(o.Q(r, c));
  k << "\nbounds.v_max: " << Num(o.bounds.v_max(0)) << " " << Num(o.bounds.v_max(1)) << " " << Num(o.bounds.v_max(2))
    << "\n";
  k << "bounds.u_max: 12 " << Num(o.bounds.u12) << " 13 " << Num(o.bounds.u13) << " 23 " << Num(o.bounds.u23) << "\n";
  k << "convention: " << ToString(o.convention) << "\n";
  const SolverOptions& s = o.solver;
  k << "solver: kind " << int(s.kind) << " support_threshold " << Num(s.support_threshold) << " polish " << s.polish
    << " clp_warm_start " << s.clp_warm_start << " ipopt_tolerance " << Num(s.ipopt_tolerance)
    << " ipopt_max_iterations " << s.ipopt_max_iterations << " optimality_tolerance " << Num(s.optimality_tolerance)
    << " fast_pricing_tolerance " << Num(s.fast_pricing_tolerance) << "\n";
  return k.str();
}

std::string PlanCacheKey(const PlanOptions& o) {
  std::ostringstream k;
  k << "standcal joint plan, format " << kFormat << "\n" << OwnOptimaKey(o);
  const JointOptions& j = o.joint;
  k << "plan: joint " << j.joint << " search " << ToString(j.search) << " tolerance " << Num(j.tolerance)
    << " milp_time_limit_s " << Num(j.milp_time_limit_s) << " pool_slack " << Num(j.pool_slack) << " restarts "
    << j.restarts << " local_search_iterations " << j.local_search_iterations << " exchange_time_limit_s "
    << Num(j.exchange_time_limit_s) << " exchange_max_moves " << j.exchange_max_moves << "\n";
  k << "plan.speed_deg_s: " << Num(o.motion.speed_deg_s[0]) << " " << Num(o.motion.speed_deg_s[1]) << "\n";
  k << "plan.accel_deg_s2: " << Num(o.motion.accel_deg_s2[0]) << " " << Num(o.motion.accel_deg_s2[1]) << "\n";
  return k.str();
}

std::string PlanCacheKeyHash(const std::string& key) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : key) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return fmt::format("{:016x}", static_cast<unsigned long long>(h));
}

PlanCacheEntry MakePlanCacheEntry(const Plan& plan) {
  PlanCacheEntry e;
  e.key = PlanCacheKey(plan.options);
  for (const auto& p : plan.positions)
    e.points.push_back({IndexOf(plan.options.grid.alpha, p.alpha_deg), IndexOf(plan.options.grid.beta, p.beta_deg)});
  if (plan.joint) e.report = *plan.joint;
  e.report.targets.clear();
  e.computed_utc = UtcNow();
  return e;
}

std::string PlanCacheEntryToYaml(const PlanCacheEntry& e, const Plan& plan) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  out << YAML::Key << "standcal_joint_plan_cache" << YAML::Value << kFormat;
  out << YAML::Key << "computed_utc" << YAML::Value << e.computed_utc;
  out << YAML::Key << "key" << YAML::Value << YAML::Literal << e.key;
  out << YAML::Key << "positions" << YAML::Value << YAML::BeginSeq;
  for (const auto& [a, b] : e.points)
    out << YAML::Flow << YAML::BeginMap << YAML::Key << "alpha_index" << YAML::Value << a << YAML::Key << "beta_index"
        << YAML::Value << b << YAML::Key << "alpha" << YAML::Value << plan.options.grid.alpha.Value(a) << YAML::Key
        << "beta" << YAML::Value << plan.options.grid.beta.Value(b) << YAML::EndMap;
  out << YAML::EndSeq;
  const JointReport& j = e.report;
  out << YAML::Key << "search" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "tolerance" << YAML::Value << j.tolerance;
  out << YAML::Key << "seconds" << YAML::Value << j.seconds;
  out << YAML::Key << "lower_bound" << YAML::Value << j.lower_bound;
  out << YAML::Key << "lower_bound_targets" << YAML::Value << YAML::Flow << j.lower_bound_targets;
  out << YAML::Key << "rank_bound" << YAML::Value << j.rank_bound;
  out << YAML::Key << "pool_exact" << YAML::Value << j.pool_exact;
  out << YAML::Key << "proven_optimal" << YAML::Value << j.proven_optimal;
  out << YAML::Key << "pool_positions" << YAML::Value << j.pool_positions;
  out << YAML::Key << "pool_columns" << YAML::Value << j.pool_columns;
  out << YAML::Key << "heuristic_positions" << YAML::Value << j.heuristic_positions;
  out << YAML::Key << "restarts" << YAML::Value << j.restarts;
  out << YAML::Key << "milp_positions" << YAML::Value << j.milp_positions;
  out << YAML::Key << "milp_status" << YAML::Value << j.milp_status;
  out << YAML::Key << "exchange_positions" << YAML::Value << j.exchange_positions;
  out << YAML::Key << "exchange_status" << YAML::Value << j.exchange_status;
  out << YAML::EndMap << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

PlanCacheEntry PlanCacheEntryFromYaml(const config::Section& file) {
  file.RejectUnknownKeys({"standcal_joint_plan_cache", "computed_utc", "key", "positions", "search"});
  if (file.Integer("standcal_joint_plan_cache", std::nullopt, 0) != kFormat)
    file.Fail("standcal_joint_plan_cache",
              "expected format " + std::to_string(kFormat) + " (written by another version)");
  PlanCacheEntry e;
  e.computed_utc = file.String("computed_utc", "");
  e.key = file.String("key");
  const YAML::Node ps = file.node()["positions"];
  if (!ps.IsSequence() || ps.size() == 0) file.Fail("positions", "expected a list of {alpha_index, beta_index}");
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const config::Section p(file.file(), "positions[" + std::to_string(i) + "]", ps[i]);
    e.points.push_back({int(p.Integer("alpha_index", std::nullopt, 0, 1000000)),
                        int(p.Integer("beta_index", std::nullopt, 0, 1000000))});
  }
  const config::Section s = file.Child("search");
  JointReport& j = e.report;
  j.tolerance = s.Number("tolerance", std::nullopt, 0.0);
  j.seconds = s.Number("seconds", 0.0, 0.0);
  j.lower_bound = int(s.Integer("lower_bound", std::nullopt, 0));
  j.rank_bound = int(s.Integer("rank_bound", 0, 0));
  j.pool_exact = s.Boolean("pool_exact", false);
  j.proven_optimal = s.Boolean("proven_optimal", false);
  j.pool_positions = int(s.Integer("pool_positions", 0, 0));
  j.pool_columns = s.Integer("pool_columns", 0, 0);
  j.heuristic_positions = int(s.Integer("heuristic_positions", 0, 0));
  j.restarts = int(s.Integer("restarts", 0, 0));
  j.milp_positions = int(s.Integer("milp_positions", 0, 0));
  j.milp_status = s.String("milp_status", "");
  j.exchange_positions = int(s.Integer("exchange_positions", 0, 0));
  j.exchange_status = s.String("exchange_status", "");
  if (const YAML::Node t = s.node()["lower_bound_targets"]; t.IsSequence())
    for (const auto& n : t) j.lower_bound_targets.push_back(n.as<std::string>());
  return e;
}

std::optional<Plan> ProvePlanFromEntry(const PlanOptions& options, const Plan& own, const PlanCacheEntry& entry,
                                       const std::string& source, std::string* why) {
  const auto t0 = Clock::now();
  auto refuse = [&](const std::string& reason) -> std::optional<Plan> {
    if (why) *why = reason;
    return std::nullopt;
  };
  if (!own.summary.ok) return refuse("the own optima failed: " + own.summary.message);
  for (const auto& t : own.targets)
    if (t.status != SolveStatus::kOptimal || t.dual.isZero())
      return refuse("target " + t.target.name + " has no certified optimum on the full grid");
  const int na = options.grid.alpha.Count(), nb = options.grid.beta.Count();
  for (const auto& [a, b] : entry.points)
    if (a < 0 || a >= na || b < 0 || b >= nb)
      return refuse("position (" + std::to_string(a) + ", " + std::to_string(b) + ") is not a grid point");
  const AdmissibleSet set = BuildAdmissibleSet(options.grid, options.Q, options.bounds);
  JointResult jr;
  const std::string bad =
      ResolveOnPoints(set, own.targets, entry.points, options.joint.tolerance, options.solver, jr.targets);
  if (!bad.empty())
    return refuse("re-solved on its positions, not within tolerance " + Num(options.joint.tolerance) + ": " + bad);
  jr.ok = true;
  jr.report = entry.report;
  jr.report.tolerance = options.joint.tolerance;
  jr.report.source = source;
  jr.report.targets = CompareWithOwn(own.targets, jr.targets);
  // Positions the re-solve leaves unused (none for a minimal set) drop out of
  // the plan; the bound stays a bound on the fewer positions.
  Plan plan = FinishJointPlan(options, own, std::move(jr), Since(t0));
  plan.joint->lower_bound = std::min(plan.joint->lower_bound, int(plan.positions.size()));
  plan.joint->proven_optimal = plan.joint->proven_optimal && plan.joint->lower_bound >= int(plan.positions.size());
  if (!plan.summary.ok) return refuse(plan.summary.message);
  return plan;
}

JointPlanner::JointPlanner(PlanCacheOptions cache) : cache_(std::move(cache)) {}

const Plan& JointPlanner::OwnOptima(const PlanOptions& options) {
  const std::string key = OwnOptimaKey(options);
  auto it = own_.find(key);
  if (it == own_.end()) it = own_.emplace(key, ComputeOwnOptima(options)).first;
  return it->second;
}

Plan JointPlanner::JointPlanAt(const PlanOptions& options, double tolerance, PlanProvenance* how) {
  PlanOptions o = options;
  o.joint.joint = true;
  o.joint.tolerance = tolerance;
  return Obtain(o, how);
}

Plan JointPlanner::Obtain(const PlanOptions& options, PlanProvenance* how) {
  PlanProvenance local;
  PlanProvenance& h = how ? *how : local;
  h = {};
  const auto t0 = Clock::now();
  if (!options.joint.joint || !options.Validate().ok()) {
    Plan plan = ComputePlan(options);
    h.wall_seconds = Since(t0);
    return plan;
  }
  const std::string key = PlanCacheKey(options);
  auto it = joint_.find(key);
  if (it == joint_.end()) {
    Plan plan = FromCacheOrCompute(options, key, h);
    if (!plan.summary.ok) {
      h.wall_seconds = Since(t0);
      return plan;
    }
    it = joint_.emplace(key, std::move(plan)).first;
  } else {
    h.from_cache = it->second.joint && it->second.joint->source != "computed";
    h.note = "already obtained in this process";
  }
  // Same key: only what the key leaves out may differ — sigma, the envelope,
  // the per-position times. The positions and the moves stay.
  Plan plan = it->second;
  plan.options = options;
  if (plan.run_time) plan.run_time = WithPerPositionTimes(*plan.run_time, options.motion);
  if (plan.joint) plan.joint->union_run_time = WithPerPositionTimes(plan.joint->union_run_time, options.motion);
  h.wall_seconds = Since(t0);
  return plan;
}

Plan JointPlanner::FromCacheOrCompute(const PlanOptions& options, const std::string& key, PlanProvenance& h) {
  const std::string name = PlanCacheKeyHash(key) + ".yaml";
  auto note = [&](const std::string& text) { h.note += (h.note.empty() ? "" : "; ") + text; };
  for (const std::string& dir : cache_.dirs) {
    const fs::path file = fs::path(dir) / name;
    std::error_code ec;
    if (!fs::exists(file, ec)) continue;
    PlanCacheEntry entry;
    try {
      entry = PlanCacheEntryFromYaml(config::Section::LoadFile(file.string()));
    } catch (const std::exception& e) {
      note(file.string() + " not used (unreadable: " + e.what() + ")");
      continue;
    }
    if (entry.key != key) {
      note(file.string() + " not used (made for another configuration)");
      continue;
    }
    std::string why;
    std::optional<Plan> proved = ProvePlanFromEntry(options, OwnOptima(options), entry, "cache " + file.string(), &why);
    if (!proved) {
      note(file.string() + " not used (" + why + ")");
      continue;
    }
    h.from_cache = true;
    h.file = file.string();
    return std::move(*proved);
  }
  Plan plan = ComputeJointFromOwn(options, OwnOptima(options));
  if (!plan.summary.ok || cache_.dirs.empty()) return plan;
  // Written whole or not at all (standcal/common/atomic_file.hpp): a reader
  // never sees half an entry, and two processes computing the same plan at
  // once each write a whole one.
  const fs::path dir = cache_.dirs.front();
  const fs::path file = dir / name;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (Status s = WriteFileAtomically(file, PlanCacheEntryToYaml(MakePlanCacheEntry(plan), plan)); !s) {
    note("the plan could not be cached in " + dir.string() + " (" + s.error().message + ")");
  } else {
    h.file = file.string();
  }
  return plan;
}

}  // namespace standcal::estimator
