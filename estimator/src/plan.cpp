#include "standcal/estimator/plan.hpp"

#include "standcal/estimator/joint_plan.hpp"

#include <yaml-cpp/yaml.h>

#include <fmt/format.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

namespace standcal::estimator {

namespace {
double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// `mounting:` — Q (a 3×3 rotation) or angles_deg; absent: `Q` is left as it is.
void ReadMounting(const config::Section& mounting, Eigen::Matrix3d& Q) {
  mounting.RejectUnknownKeys({"Q", "angles_deg"});
  if (mounting.Has("Q") && mounting.Has("angles_deg"))
    mounting.Fail("Q", "give either Q (3×3 rotation) or angles_deg ([a, b, c]), not both");
  if (mounting.Has("Q")) {
    const auto rows = mounting.NumberRows("Q", 3, 3);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Q(r, c) = rows[r][c];
    if (auto e = ValidateRotation(Q); !e.empty())
      mounting.Fail("Q", "expected a rotation matrix (orthonormal, det +1): " + e);
  } else if (mounting.Has("angles_deg")) {
    const auto a = mounting.Numbers("angles_deg", 3);
    Q = MountingFromAngles(a[0] * kDegToRad, a[1] * kDegToRad, a[2] * kDegToRad);
  }
}

// The block's own bounds in `bounds:` (the mounting angles' u_max for
// admissibility, and the envelope); keys not given keep `o`'s values.
void ReadBlockBounds(const config::Section& bounds, PlanOptions& o) {
  const config::Section u = bounds.Child("u_max");
  u.RejectUnknownKeys({"12", "13", "23"});
  o.bounds.u12 = u.Number("12", o.bounds.u12, 0.0, 0.5);
  o.bounds.u13 = u.Number("13", o.bounds.u13, 0.0, 0.5);
  o.bounds.u23 = u.Number("23", o.bounds.u23, 0.0, 0.5);
  // The envelope (envelope.hpp): not used by the plan.
  o.envelope.scale_max = bounds.Number("scale_max", o.envelope.scale_max, 1e-6, 0.2);
  o.envelope.misalignment_max = bounds.Number("misalignment_max", o.envelope.misalignment_max, 1e-6, 0.2);
  o.envelope.bias_max = bounds.Number("bias_max", o.envelope.bias_max, 1e-6, 0.5);
}

// A group (accelerometer) without one admissible grid point has no plan:
// say so at start-up, as a configuration error at `where` naming the bounds,
// rather than when the plan is computed. Early exit per group; very large
// grids are left to the plan computation (which reports the same).
void CheckEveryGroupAdmissible(const config::Section& where, const PlanOptions& o, long max_points,
                               const std::string& what) {
  if (o.grid.NumPoints() > max_points) return;
  const int na = o.grid.alpha.Count(), nb = o.grid.beta.Count();
  for (int p = 0; p < 3; ++p) {
    bool found = false;
    for (int i = 0; i < na && !found; ++i)
      for (int j = 0; j < nb && !found; ++j)
        found = SignMargin(o.Q, o.bounds, o.grid.alpha.Value(i) * kDegToRad, o.grid.beta.Value(j) * kDegToRad, p) >
                kMinSignMargin;
    if (!found)
      where.Fail("", "no grid point is admissible for group " + std::to_string(p + 1) + " (accelerometer " +
                         std::to_string(p + 1) + ") with " + what +
                         ": widen the grid (grid.alpha, grid.beta) or lower bounds.v_max / bounds.u_max");
  }
}

}  // namespace

Status PlanOptions::Validate() const {
  if (Status s = grid.Validate(); !s) return s;
  if (auto e = ValidateRotation(Q); !e.empty()) return InvalidArgument("mounting.Q: " + e);
  if (Status s = bounds.Validate(); !s) return s;
  if (Status s = envelope.Validate(); !s) return s;
  if (sigma && !(*sigma > 0)) return InvalidArgument("sigma: must be > 0 (units of z, fractions of g)");
  if (Status s = solver.Validate(); !s) return s;
  if (Status s = joint.Validate(); !s) return s;
  if (Status s = motion.Validate(); !s) return s;
  return OkStatus();
}

PlanOptions PlanOptions::FromYaml(const config::Section& root, long admissibility_scan_max_points,
                                  PlanDefaults defaults) {
  PlanOptions o;
  const config::Section grid = root.Child("grid");
  grid.RejectUnknownKeys({"alpha", "beta"});
  for (const char* axis : {"alpha", "beta"}) {
    GridAxis& g = std::string(axis) == "alpha" ? o.grid.alpha : o.grid.beta;
    if (grid.Has(axis) && !grid.node()[axis].IsSequence())
      grid.Fail(axis, "expected [start, stop, step] in degrees (e.g. [0, 360, 1]), not a single value");
    const auto v = grid.Numbers(axis, 3, std::vector<double>{g.start_deg, g.stop_deg, g.step_deg});
    g = {v[0], v[1], v[2]};
    if (Status s = g.Validate(grid.KeyPath(axis)); !s)
      grid.Fail(axis,
                "expected [start, stop, step] in degrees with step > 0, start <= stop, "
                "within [-360, 720]: " +
                    s.error().message);
  }

  ReadMounting(root.Child("mounting"), o.Q);

  const config::Section bounds = root.Child("bounds");
  bounds.RejectUnknownKeys({"v_max", "u_max", "scale_max", "misalignment_max", "bias_max"});
  const auto v = bounds.Numbers("v_max", 3, std::vector<double>{0, 0, 0});
  for (int k = 0; k < 3; ++k) {
    if (!(v[k] >= 0 && v[k] <= 0.5)) bounds.Fail("v_max", "expected three bounds in radians, each in [0, 0.5]");
    o.bounds.v_max(k) = v[k];
  }
  ReadBlockBounds(bounds, o);

  o.convention = *ConventionFromString(root.Choice("convention", {"A1", "A2"}, std::string("A1")));
  if (root.Has("sigma")) o.sigma = root.Number("sigma", std::nullopt, 1e-15, 1.0);

  const config::Section solver = root.Child("solver");
  solver.RejectUnknownKeys({"kind", "support_threshold", "polish", "clp_warm_start", "ipopt_tolerance",
                            "ipopt_max_iterations", "fast_pricing_tolerance"});
  const std::string kind = solver.Choice("kind", {"fast", "clp", "ipopt"}, std::string("fast"));
  o.solver.kind = kind == "ipopt" ? SolverKind::kIpopt : kind == "clp" ? SolverKind::kClp : SolverKind::kFast;
  o.solver.fast_pricing_tolerance =
      solver.Number("fast_pricing_tolerance", o.solver.fast_pricing_tolerance, 1e-15, 1e-6);
  o.solver.support_threshold = solver.Number("support_threshold", o.solver.support_threshold, 1e-15, 1e-3);
  o.solver.polish = solver.Boolean("polish", o.solver.polish);
  o.solver.clp_warm_start = solver.Boolean("clp_warm_start", o.solver.clp_warm_start);
  o.solver.ipopt_tolerance = solver.Number("ipopt_tolerance", o.solver.ipopt_tolerance, 1e-14, 1e-4);
  o.solver.ipopt_max_iterations =
      int(solver.Integer("ipopt_max_iterations", o.solver.ipopt_max_iterations, 1, 1000000));

  // `plan:` joint plan and motion.
  const config::Section plan = root.Child("plan");
  plan.RejectUnknownKeys({"joint", "search", "tolerance", "milp_time_limit_s", "pool_slack", "restarts",
                          "local_search_iterations", "exchange_time_limit_s", "exchange_max_moves", "speed_deg_s",
                          "accel_deg_s2", "settle_s", "dwell_s"});
  // The search's preset first: restarts, local_search_iterations,
  // exchange_time_limit_s and exchange_max_moves given explicitly override it.
  const std::string search = plan.Choice("search", {"thorough", "quick"}, std::string(ToString(defaults.search)));
  o.joint = JointOptions::ForSearch(search == "quick" ? JointSearch::kQuick : JointSearch::kThorough);
  o.joint.joint = plan.Boolean("joint", defaults.joint);
  o.joint.tolerance = plan.Number("tolerance", o.joint.tolerance, 0.0, 10.0);
  o.joint.milp_time_limit_s = plan.Number("milp_time_limit_s", o.joint.milp_time_limit_s, 0.0, 86400.0);
  if (plan.Has("pool_slack")) o.joint.pool_slack = plan.Number("pool_slack", std::nullopt, 0.0, 1.0);
  o.joint.restarts = int(plan.Integer("restarts", o.joint.restarts, 1, 100000));
  o.joint.local_search_iterations =
      int(plan.Integer("local_search_iterations", o.joint.local_search_iterations, 0, 10000000));
  o.joint.exchange_time_limit_s = plan.Number("exchange_time_limit_s", o.joint.exchange_time_limit_s, 0.0, 86400.0);
  o.joint.exchange_max_moves = int(plan.Integer("exchange_max_moves", o.joint.exchange_max_moves, 0, 10000000));
  for (const char* key : {"speed_deg_s", "accel_deg_s2"}) {
    auto& dst = std::string(key) == "speed_deg_s" ? o.motion.speed_deg_s : o.motion.accel_deg_s2;
    const auto v = plan.Numbers(key, 2, std::vector<double>{dst[0], dst[1]});
    if (!(v[0] > 0 && v[1] > 0)) plan.Fail(key, "expected [alpha, beta] in degrees per second (squared), each > 0");
    dst = {v[0], v[1]};
  }
  o.motion.settle_s = plan.Number("settle_s", o.motion.settle_s, 0.0, 3600.0);
  o.motion.dwell_s = plan.Number("dwell_s", o.motion.dwell_s, 0.0, 36000.0);
  if (Status s = o.Validate(); !s) root.Fail("", s.error().message);

  CheckEveryGroupAdmissible(grid, o, admissibility_scan_max_points, "bounds.v_max / bounds.u_max and this mounting");
  return o;
}

PlanOptions PlanOptions::ForBlock(const PlanOptions& shared, const config::Section& entry,
                                  long admissibility_scan_max_points) {
  PlanOptions o = shared;
  if (!entry.Has("mounting"))
    entry.Fail("mounting",
               "required in every blocks entry: {Q: [[..], [..], [..]]} or {angles_deg: [a, b, c]}, "
               "the block's nominal mounting on the fixture (x_z = Q x_f, MODEL.md §1)");
  ReadMounting(entry.Child("mounting"), o.Q);
  const config::Section bounds = entry.Child("bounds");
  bounds.RejectUnknownKeys({"u_max", "scale_max", "misalignment_max", "bias_max"});
  ReadBlockBounds(bounds, o);
  if (Status s = o.Validate(); !s) entry.Fail("", s.error().message);
  CheckEveryGroupAdmissible(entry, o, admissibility_scan_max_points,
                            "bounds.v_max, this block's u_max and its mounting");
  return o;
}

std::string PlanSummary::BriefReport() const {
  return fmt::format(
      "{}: {} targets, {} positions; {} admissible candidates of {} grid points "
      "(groups {}/{}/{}); admissible set {:.2f} s, solve {:.2f} s{}{}",
      ok ? "OK" : "FAILED", targets_solved, positions, candidates, grid_points, candidates_per_group[0],
      candidates_per_group[1], candidates_per_group[2], admissible_seconds, solve_seconds, message.empty() ? "" : "; ",
      message);
}

std::vector<PlanPosition> UnionOfPositions(const std::vector<TargetSolution>& targets) {
  // Keyed by angles rounded to 1e-9°, so grid values computed the same way meet.
  std::map<std::pair<long long, long long>, PlanPosition> by_angle;
  for (const auto& t : targets)
    for (const auto& w : t.weights) {
      const auto key = std::make_pair(std::llround(w.alpha_deg * 1e9), std::llround(w.beta_deg * 1e9));
      PlanPosition& p = by_angle[key];
      p.alpha_deg = w.alpha_deg;
      p.beta_deg = w.beta_deg;
      if (std::find(p.targets.begin(), p.targets.end(), t.target.name) == p.targets.end())
        p.targets.push_back(t.target.name);
      if (std::find(p.groups.begin(), p.groups.end(), w.group) == p.groups.end()) p.groups.push_back(w.group);
    }
  std::vector<PlanPosition> out;
  for (auto& [key, p] : by_angle) {
    std::sort(p.groups.begin(), p.groups.end());
    out.push_back(std::move(p));
  }
  return out;
}

namespace {
// Counts, union of positions and the verdict, once the targets are solved.
void FinishPlan(Plan& plan) {
  PlanSummary& s = plan.summary;
  std::string failed;
  for (const auto& t : plan.targets) {
    if (t.status == SolveStatus::kOptimal)
      ++s.targets_solved;
    else
      failed += (failed.empty() ? "" : ", ") + t.target.name + " (" + t.message + ")";
  }
  plan.positions = UnionOfPositions(plan.targets);
  s.positions = int(plan.positions.size());
  s.ok = failed.empty();
  if (!failed.empty()) s.message = "not solved: " + failed;
}
}  // namespace

std::vector<PlanPosition> OrderForMoveTime(const std::vector<PlanPosition>& positions, const MotionOptions& motion) {
  std::vector<std::pair<double, double>> points;
  for (const auto& p : positions) points.push_back({p.alpha_deg, p.beta_deg});
  std::vector<PlanPosition> out;
  for (int i : OrderPointsForMoveTime(points, motion)) out.push_back(positions[i]);
  return out;
}

RunTime ExpectedRunTime(const std::vector<PlanPosition>& positions, const MotionOptions& motion) {
  std::vector<std::pair<double, double>> points;
  for (const auto& p : positions) points.push_back({p.alpha_deg, p.beta_deg});
  return ExpectedRunTime(points, motion);
}

namespace {
Plan ComputeOwnPlan(const PlanOptions& options);
}  // namespace

Plan ComputeOwnOptima(const PlanOptions& options) {
  PlanOptions own_options = options;
  own_options.joint.joint = false;
  own_options.solver.kind = SolverKind::kFast;
  return ComputeOwnPlan(own_options);
}

Plan FinishJointPlan(const PlanOptions& options, const Plan& own, JointResult jr, double seconds) {
  Plan plan;
  plan.options = options;
  plan.summary = own.summary;
  PlanSummary& s = plan.summary;
  s.solve_seconds += seconds;
  if (jr.targets.empty()) {
    s.ok = false;
    s.message = "joint plan: " + jr.message;
    plan.targets = own.targets;
    return plan;
  }
  plan.targets = std::move(jr.targets);
  plan.positions = OrderForMoveTime(UnionOfPositions(plan.targets), options.motion);
  plan.run_time = ExpectedRunTime(plan.positions, options.motion);
  jr.report.union_positions = int(own.positions.size());
  jr.report.union_run_time = ExpectedRunTime(OrderForMoveTime(own.positions, options.motion), options.motion);
  plan.joint = std::move(jr.report);
  s.targets_solved = 0;
  for (const auto& t : plan.targets) s.targets_solved += t.status == SolveStatus::kOptimal;
  s.positions = int(plan.positions.size());
  s.ok = jr.ok && s.targets_solved == int(plan.targets.size());
  s.message = fmt::format("joint plan, tolerance {:g}: {} positions (lower bound {}; union of own plans {})",
                          options.joint.tolerance, s.positions, plan.joint->lower_bound, plan.joint->union_positions);
  if (plan.joint->source != "computed") s.message += "; " + plan.joint->source;
  if (!jr.message.empty()) s.message += "; " + jr.message;
  return plan;
}

// Joint plan: own optima first (the fast solver on the admissible set, for
// its dual certificates), then ComputeJointPlan, then the visiting order.
Plan ComputeJointFromOwn(const PlanOptions& options, const Plan& own) {
  if (!own.summary.ok) {
    Plan failed = own;
    failed.options = options;
    return failed;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const AdmissibleSet set = BuildAdmissibleSet(options.grid, options.Q, options.bounds);
  JointResult jr = ComputeJointPlan(set, own.targets, options.joint, options.solver);
  return FinishJointPlan(options, own, std::move(jr), Seconds(t0));
}

Plan ComputePlan(const PlanOptions& options) {
  if (options.joint.joint && options.Validate().ok()) return ComputeJointFromOwn(options, ComputeOwnOptima(options));
  return ComputeOwnPlan(options);
}

namespace {
Plan ComputeOwnPlan(const PlanOptions& options) {
  Plan plan;
  plan.options = options;
  PlanSummary& s = plan.summary;
  if (Status v = options.Validate(); !v) {
    s.message = v.error().message;
    return plan;
  }
  if (options.solver.kind == SolverKind::kFast) {
    // The fast solver decides admissibility itself while streaming over the
    // grid; the candidate set is never materialised.
    const auto t0 = std::chrono::steady_clock::now();
    GridSolveInfo info;
    plan.targets = MakeSolver(options.solver)
                       ->SolveGrid(options.grid, options.Q, options.bounds, Targets(options.convention), info);
    s.admissible_seconds = info.admissible_seconds;
    s.solve_seconds = Seconds(t0) - info.admissible_seconds;
    s.grid_points = options.grid.NumPoints();
    s.candidates = info.candidates;
    s.candidates_per_group = info.per_group;
    for (int p = 0; p < 3; ++p)
      if (info.per_group[p] == 0) {
        s.message = "no grid point is admissible for group " + std::to_string(p + 1) + " (accelerometer " +
                    std::to_string(p + 1) + "): widen the grid or lower bounds.v_max / bounds.u_max";
        plan.targets.clear();
        return plan;
      }
    FinishPlan(plan);
    return plan;
  }
  auto t0 = std::chrono::steady_clock::now();
  const AdmissibleSet set = BuildAdmissibleSet(options.grid, options.Q, options.bounds);
  s.admissible_seconds = Seconds(t0);
  s.grid_points = options.grid.NumPoints();
  s.candidates = long(set.candidates.size());
  s.candidates_per_group = set.per_group;
  for (int p = 0; p < 3; ++p)
    if (set.per_group[p] == 0) {
      s.message = "no grid point is admissible for group " + std::to_string(p + 1) + " (accelerometer " +
                  std::to_string(p + 1) + "): widen the grid or lower bounds.v_max / bounds.u_max";
      return plan;
    }
  t0 = std::chrono::steady_clock::now();
  plan.targets = MakeSolver(options.solver)->SolveAll(set, Targets(options.convention));
  s.solve_seconds = Seconds(t0);
  FinishPlan(plan);
  return plan;
}
}  // namespace

namespace {
void EmitDouble(YAML::Emitter& out, double v) { out << v; }
}  // namespace

std::string PlanToYaml(const Plan& plan) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  out << YAML::Key << "convention" << YAML::Value << ToString(plan.options.convention);
  if (plan.options.sigma) {
    out << YAML::Key << "sigma" << YAML::Value;
    EmitDouble(out, *plan.options.sigma);
  }
  out << YAML::Key << "grid" << YAML::Value << YAML::BeginMap;
  for (const auto& [name, g] :
       {std::pair<const char*, GridAxis>{"alpha", plan.options.grid.alpha}, {"beta", plan.options.grid.beta}})
    out << YAML::Key << name << YAML::Value << YAML::Flow << YAML::BeginSeq << g.start_deg << g.stop_deg << g.step_deg
        << YAML::EndSeq;
  out << YAML::EndMap;
  out << YAML::Key << "mounting" << YAML::Value << YAML::BeginMap << YAML::Key << "Q" << YAML::Value << YAML::BeginSeq;
  for (int r = 0; r < 3; ++r)
    out << YAML::Flow << YAML::BeginSeq << plan.options.Q(r, 0) << plan.options.Q(r, 1) << plan.options.Q(r, 2)
        << YAML::EndSeq;
  out << YAML::EndSeq << YAML::EndMap;
  out << YAML::Key << "bounds" << YAML::Value << YAML::BeginMap << YAML::Key << "v_max" << YAML::Value << YAML::Flow
      << YAML::BeginSeq << plan.options.bounds.v_max(0) << plan.options.bounds.v_max(1) << plan.options.bounds.v_max(2)
      << YAML::EndSeq << YAML::Key << "u_max" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "12"
      << YAML::Value << plan.options.bounds.u12 << YAML::Key << "13" << YAML::Value << plan.options.bounds.u13
      << YAML::Key << "23" << YAML::Value << plan.options.bounds.u23 << YAML::EndMap << YAML::EndMap;
  out << YAML::Key << "summary" << YAML::Value << plan.summary.BriefReport();
  if (plan.joint) {
    const JointReport& j = *plan.joint;
    out << YAML::Key << "joint" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "tolerance" << YAML::Value << j.tolerance;
    out << YAML::Key << "search" << YAML::Value << ToString(plan.options.joint.search);
    out << YAML::Key << "source" << YAML::Value << j.source;
    out << YAML::Key << "positions" << YAML::Value << int(plan.positions.size());
    out << YAML::Key << "lower_bound" << YAML::Value << j.lower_bound;
    out << YAML::Key << "lower_bound_scope" << YAML::Value << j.LowerBoundScope();
    out << YAML::Key << "pool_positions" << YAML::Value << j.pool_positions;
    out << YAML::Key << "heuristic_positions" << YAML::Value << j.heuristic_positions;
    out << YAML::Key << "restarts" << YAML::Value << j.restarts;
    out << YAML::Key << "lower_bound_targets" << YAML::Value << YAML::Flow << j.lower_bound_targets;
    out << YAML::Key << "rank_bound" << YAML::Value << j.rank_bound;
    out << YAML::Key << "milp_status" << YAML::Value << j.milp_status;
    out << YAML::Key << "milp_positions" << YAML::Value << j.milp_positions;
    out << YAML::Key << "exchange_positions" << YAML::Value << j.exchange_positions;
    out << YAML::Key << "exchange_status" << YAML::Value << j.exchange_status;
    out << YAML::Key << "proven_optimal" << YAML::Value << j.proven_optimal;
    out << YAML::Key << "union_positions" << YAML::Value << j.union_positions;
    out << YAML::Key << "union_run_time_s" << YAML::Value << j.union_run_time.total_s;
    out << YAML::Key << "targets" << YAML::Value << YAML::BeginSeq;
    for (const auto& t : j.targets)
      out << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value << t.name << YAML::Key << "own_optimum"
          << YAML::Value << t.own_optimum << YAML::Key << "joint_error" << YAML::Value << t.joint_error << YAML::Key
          << "ratio" << YAML::Value << t.ratio << YAML::EndMap;
    out << YAML::EndSeq << YAML::EndMap;
  }
  if (plan.run_time) {
    const RunTime& r = *plan.run_time;
    out << YAML::Key << "run_time" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "moves_s"
        << YAML::Value << r.moves_s << YAML::Key << "settle_s" << YAML::Value << r.settle_s << YAML::Key << "dwell_s"
        << YAML::Value << r.dwell_s << YAML::Key << "total_s" << YAML::Value << r.total_s << YAML::Key << "positions"
        << YAML::Value << r.positions << YAML::Key << "block_settle_s" << YAML::Value << r.block_settle_s
        << YAML::EndMap;
  }

  out << YAML::Key << "targets" << YAML::Value << YAML::BeginSeq;
  for (const auto& t : plan.targets) {
    out << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << t.target.name;
    out << YAML::Key << "unit" << YAML::Value << t.target.unit;
    out << YAML::Key << "a" << YAML::Value << YAML::Flow << YAML::BeginMap;
    for (int i = 0; i < kNumParameters; ++i)
      if (t.target.a(i) != 0) out << YAML::Key << (i + 1) << YAML::Value << t.target.a(i);
    out << YAML::EndMap;
    out << YAML::Key << "status" << YAML::Value << ToString(t.status);
    out << YAML::Key << "guaranteed_error" << YAML::Value << t.guaranteed_error;
    if (plan.options.sigma)
      out << YAML::Key << "guaranteed_error_physical" << YAML::Value << t.guaranteed_error * *plan.options.sigma;
    out << YAML::Key << "weights" << YAML::Value << YAML::BeginSeq;
    for (const auto& w : t.weights)
      out << YAML::Flow << YAML::BeginMap << YAML::Key << "alpha" << YAML::Value << w.alpha_deg << YAML::Key << "beta"
          << YAML::Value << w.beta_deg << YAML::Key << "group" << YAML::Value << (w.group + 1) << YAML::Key << "weight"
          << YAML::Value << w.weight << YAML::EndMap;
    out << YAML::EndSeq << YAML::EndMap;
  }
  out << YAML::EndSeq;

  out << YAML::Key << "positions" << YAML::Value << YAML::BeginSeq;
  for (const auto& p : plan.positions) {
    out << YAML::Flow << YAML::BeginMap << YAML::Key << "alpha" << YAML::Value << p.alpha_deg << YAML::Key << "beta"
        << YAML::Value << p.beta_deg << YAML::Key << "groups" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int g : p.groups) out << (g + 1);
    out << YAML::EndSeq << YAML::Key << "targets" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const auto& n : p.targets) out << n;
    out << YAML::EndSeq << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

Plan PlanFromYaml(const config::Section& file, const PlanOptions& options) {
  Plan plan;
  plan.options = options;
  const YAML::Node targets = file.node()["targets"];
  if (!targets.IsSequence()) file.Fail("targets", "expected a list of targets (a plan.yaml written by standcal plan)");
  const auto known = Targets(options.convention);
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const std::string key = "targets[" + std::to_string(k) + "]";
    const config::Section t(file.file(), key, targets[k]);
    TargetSolution s;
    const std::string name = t.String("name");
    auto it = std::find_if(known.begin(), known.end(), [&](const Target& x) { return x.name == name; });
    if (it == known.end())
      t.Fail("name", "unknown target '" + name + "' for convention " + ToString(options.convention));
    s.target = *it;
    s.status = SolveStatus::kOptimal;
    s.guaranteed_error = t.Number("guaranteed_error", std::nullopt, 0.0);
    const YAML::Node ws = targets[k]["weights"];
    if (!ws.IsSequence()) t.Fail("weights", "expected a list of {alpha, beta, group, weight}");
    for (std::size_t i = 0; i < ws.size(); ++i) {
      const config::Section w(file.file(), key + ".weights[" + std::to_string(i) + "]", ws[i]);
      s.weights.push_back({w.Number("alpha", std::nullopt, -360, 720), w.Number("beta", std::nullopt, -360, 720),
                           int(w.Integer("group", std::nullopt, 1, 3)) - 1, w.Number("weight")});
    }
    s.max_residual = UnbiasednessResidual(options.Q, s.weights, s.target.a).cwiseAbs().maxCoeff();
    if (s.max_residual > 1e-6)
      t.Fail("weights", "these weights are not unbiased for target " + name +
                            " under the configured mounting (max |Σ w f − a| = " + std::to_string(s.max_residual) +
                            "); recompute the plan");
    plan.targets.push_back(std::move(s));
  }
  plan.positions = UnionOfPositions(plan.targets);
  // Keep the file's visiting order when its `positions:` lists each point once.
  const YAML::Node listed = file.node()["positions"];
  if (listed.IsSequence() && listed.size() == plan.positions.size()) {
    std::vector<PlanPosition> ordered;
    std::vector<bool> taken(plan.positions.size(), false);
    for (std::size_t i = 0; i < listed.size(); ++i) {
      if (!listed[i].IsMap() || !listed[i]["alpha"] || !listed[i]["beta"]) break;
      double a = 0, b = 0;
      try {
        a = listed[i]["alpha"].as<double>();
        b = listed[i]["beta"].as<double>();
      } catch (const YAML::Exception&) {
        break;
      }
      for (std::size_t k = 0; k < plan.positions.size(); ++k)
        if (!taken[k] && std::abs(plan.positions[k].alpha_deg - a) < 1e-9 &&
            std::abs(plan.positions[k].beta_deg - b) < 1e-9) {
          taken[k] = true;
          ordered.push_back(plan.positions[k]);
          break;
        }
    }
    if (ordered.size() == plan.positions.size()) plan.positions = std::move(ordered);
  }
  if (const YAML::Node rt = file.node()["run_time"];
      rt.IsDefined() && rt.IsMap()) {  // a missing key is an invalid node: IsMap() would throw
    try {
      RunTime r;
      r.moves_s = rt["moves_s"].as<double>();
      r.settle_s = rt["settle_s"].as<double>();
      r.dwell_s = rt["dwell_s"].as<double>();
      r.total_s = rt["total_s"].as<double>();
      r.positions = rt["positions"].as<int>();
      if (rt["block_settle_s"])
        r.block_settle_s = rt["block_settle_s"].as<double>();  // absent before block settle was predicted
      plan.run_time = r;
    } catch (const YAML::Exception&) {
    }
  }
  plan.summary.ok = true;
  plan.summary.targets_solved = int(plan.targets.size());
  plan.summary.positions = int(plan.positions.size());
  plan.summary.message = "loaded from " + file.file();
  return plan;
}

}  // namespace standcal::estimator
