// bench_plan_time [CONFIG ...] [--search quick|thorough]
//
// Bench time at equal guaranteed errors, for each setup (default the paper's,
// config/paper-2022.yaml, and the demo's, config/demo.yaml), of
//   - the paper's per-target plans (Tables 1–2, config/paper-2022-tables.yaml:
//     101 stand positions),
//   - the union of the per-target optimal plans (the baseline: ratios are to it),
//   - the joint plan at tolerance 0 and at tolerance 0.05,
// each visited in the order of least move time from (0°, 0°), with the setup's
// per-position times (plan: settle_s, dwell_s; 2 s and 10 s, the demo's
// run.settle_time_s and run.dwell_s). Equal guaranteed errors: a plan whose
// worst target has r = error / own optimum > 1 needs σ smaller by r; with σ of
// a white-noise mean ∝ dwell^(-1/2) that is a dwell × r² (MODEL.md §5: every
// bound is σ·Σ|w|). Then the computation times, wall and CPU, cold (no plan
// cache) against a baseline measured in the same run — COIN-OR Clp's
// per-target union (what `standcal plan --solver clp` computes): the
// per-target union with the fast solver, the joint plans at tolerance 0, 0.05
// and 0.1 (the accuracy mode's default tolerances), and each joint plan from
// the cache (the proof).
// Last, the accuracy-driven choice (docs/estimator.md §Accuracy-driven runs)
// for the union's guaranteed errors at the setup's dwell (to 0.1 %): σ(T) = k·s/√(T·rate)
// for a white-noise block (s = 1e-4 ĝ per sample at 100 Hz, the demo's
// simulated block; k = 4), over the joint plans at tolerance 0 and 0.05 and
// the dwells 4 … 30 s (the ladder and each plan's shortest dwell meeting
// every requirement) — the dwell and tolerance an accuracy run would pick,
// and its bench time against the union's; then that bench time, the noise
// characterisation's stand time included, as a ratio to the continuous
// optimum found independently (a 1 ms scan of the dwell with the estimator's
// prediction), and what the ladder alone would pick.
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "standcal/config/section.hpp"
#include "standcal/estimator/plan.hpp"
#include "standcal/estimator/plan_cache.hpp"
#include "standcal/estimator/predicted_errors.hpp"
#include "standcal/planning/accuracy_choice.hpp"
#include "standcal/planning/accuracy_dwell.hpp"
#include "standcal/settings/accuracy_options.hpp"

using namespace standcal::estimator;
namespace fs = std::filesystem;

namespace {

struct Timing {
  double wall_s = 0, cpu_s = 0;
};
template <typename F>
Timing Measure(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  f();
  return {std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
          double(std::clock() - c0) / CLOCKS_PER_SEC};
}

// The paper's printed plans on this setup: positions, each target's Σ|w|,
// and how many printed (point, group) pairs are not admissible here.
struct PaperPlans {
  std::vector<PlanPosition> positions;
  std::map<std::string, double> sum_abs;
  int inadmissible = 0;
  std::string inadmissible_targets;
};
PaperPlans LoadPaperPlans(const PlanOptions& o) {
  PaperPlans p;
  std::vector<TargetSolution> solutions;
  const YAML::Node tables = YAML::LoadFile(std::string(STANDCAL_SOURCE_DIR) + "/config/paper-2022-tables.yaml");
  for (const auto& row : tables["targets"]) {
    TargetSolution s;
    s.target.name = row["name"].as<std::string>();
    double sum = 0;
    bool bad = false;
    for (const auto& w : row["plan"]) {
      WeightedPoint wp{w["alpha"].as<double>(), w["beta"].as<double>(), w["group"].as<int>() - 1,
                       w["weight"].as<double>()};
      sum += std::abs(wp.weight);
      if (SignMargin(o.Q, o.bounds, wp.alpha_deg * kDegToRad, wp.beta_deg * kDegToRad, wp.group) <= kMinSignMargin) {
        ++p.inadmissible;
        bad = true;
      }
      s.weights.push_back(wp);
    }
    if (bad) p.inadmissible_targets += (p.inadmissible_targets.empty() ? "" : ", ") + s.target.name;
    p.sum_abs[s.target.name] = sum;
    solutions.push_back(std::move(s));
  }
  p.positions = UnionOfPositions(solutions);
  return p;
}

struct Row {
  std::string name;
  int positions = 0;
  double worst_ratio = 1;  // max over targets of error / own optimum
  RunTime time;            // at equal guaranteed errors (dwell × max(r, 1)²)
  std::string note;
};

RunTime EqualErrorTime(const std::vector<PlanPosition>& ordered, MotionOptions m, double worst_ratio) {
  const double r = std::max(worst_ratio, 1.0);
  m.dwell_s *= r * r;
  return ExpectedRunTime(ordered, m);
}

double WorstRatio(const Plan& plan) {
  double worst = 0;
  if (plan.joint)
    for (const auto& t : plan.joint->targets) worst = std::max(worst, t.ratio);
  return worst;
}

void PrintRows(const std::vector<Row>& rows, double baseline_s, double paper_s) {
  std::printf("  %-40s %9s %11s %8s %8s %8s %9s %9s %8s %8s\n", "plan", "positions", "worst e/opt", "moves s",
              "settle s", "dwell s", "total s", "vs union", "vs paper", "");
  for (const auto& r : rows)
    std::printf("  %-40s %9d %11.7f %8.1f %8.1f %8.1f %9.1f %8.3fx %8.3fx  %s\n", r.name.c_str(), r.positions,
                r.worst_ratio, r.time.moves_s, r.time.settle_s, r.time.dwell_s, r.time.total_s,
                r.time.total_s / baseline_s, r.time.total_s / paper_s, r.note.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> configs;
  std::string search;  // empty: the run's default (quick)
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
      std::printf(
          "usage: bench_plan_time [CONFIG ...] [--search quick|thorough]\n"
          "  CONFIG: run configurations (default config/paper-2022.yaml and config/demo.yaml)\n");
      return 0;
    }
    if (!std::strcmp(argv[i], "--search")) {
      if (i + 1 >= argc || (std::strcmp(argv[i + 1], "quick") && std::strcmp(argv[i + 1], "thorough"))) {
        std::fprintf(stderr, "bench_plan_time: --search takes quick or thorough\n");
        return 2;
      }
      search = argv[++i];
    } else if (argv[i][0] == '-') {
      std::fprintf(stderr, "bench_plan_time: unknown option %s (try --help)\n", argv[i]);
      return 2;
    } else {
      configs.push_back(argv[i]);
    }
  }
  if (configs.empty())
    configs = {std::string(STANDCAL_SOURCE_DIR) + "/config/paper-2022.yaml",
               std::string(STANDCAL_SOURCE_DIR) + "/config/demo.yaml"};
  std::printf(
      "bench_plan_time: bench time at equal guaranteed errors; ratios to the union of the per-target plans "
      "and to the paper's plans, measured in this run; %ld online CPUs\n",
      sysconf(_SC_NPROCESSORS_ONLN));
  for (const std::string& file : configs) {
    PlanOptions o;
    try {
      const auto root = standcal::config::Section::LoadFile(file);
      o = PlanOptions::FromYaml(root, PlanOptions::kAdmissibilityScanMaxPoints, PlanDefaults::ForRun());
    } catch (const standcal::config::ConfigError& e) {
      std::fprintf(stderr, "bench_plan_time: configuration error: %s\n", e.what());
      return 2;
    }
    if (!search.empty()) {
      const JointOptions preset =
          JointOptions::ForSearch(search == "thorough" ? JointSearch::kThorough : JointSearch::kQuick);
      o.joint.search = preset.search;
      o.joint.restarts = preset.restarts;
      o.joint.local_search_iterations = preset.local_search_iterations;
      o.joint.exchange_time_limit_s = preset.exchange_time_limit_s;
      o.joint.exchange_max_moves = preset.exchange_max_moves;
    }
    std::printf(
        "\n== %s: v_max [%g, %g, %g], u_max {12: %g, 13: %g, 23: %g}; per position settle %g s, block settle "
        "%g s, dwell %g s; speeds [%g, %g] deg/s, accelerations [%g, %g] deg/s^2; plan.search %s ==\n",
        file.c_str(), o.bounds.v_max(0), o.bounds.v_max(1), o.bounds.v_max(2), o.bounds.u12, o.bounds.u13, o.bounds.u23,
        o.motion.settle_s, o.motion.block_settle_s, o.motion.dwell_s, o.motion.speed_deg_s[0], o.motion.speed_deg_s[1],
        o.motion.accel_deg_s2[0], o.motion.accel_deg_s2[1], ToString(o.joint.search));

    // The baseline of the computation times: Clp's per-target union.
    PlanOptions clp_options = o;
    clp_options.joint.joint = false;
    clp_options.solver.kind = SolverKind::kClp;
    Plan clp_union;
    const Timing clp_time = Measure([&] { clp_union = ComputePlan(clp_options); });
    if (!clp_union.summary.ok) {
      std::printf("  Clp per-target union failed: %s\n", clp_union.summary.message.c_str());
      return 1;
    }
    Plan own;
    const Timing own_time = Measure([&] { own = ComputeOwnOptima(o); });
    if (!own.summary.ok) {
      std::printf("  own optima failed: %s\n", own.summary.message.c_str());
      return 1;
    }
    std::map<std::string, double> optimum;
    for (const auto& t : own.targets) optimum[t.target.name] = t.guaranteed_error;

    std::vector<Row> rows;
    // The paper's plans.
    const PaperPlans paper = LoadPaperPlans(o);
    {
      Row r;
      r.name = "paper's per-target plans (Tables 1-2)";
      r.positions = int(paper.positions.size());
      r.worst_ratio = 0;
      for (const auto& [name, sum] : paper.sum_abs) r.worst_ratio = std::max(r.worst_ratio, sum / optimum[name]);
      r.time = EqualErrorTime(OrderForMoveTime(paper.positions, o.motion), o.motion, r.worst_ratio);
      r.note = paper.inadmissible == 0
                   ? "all points admissible"
                   : std::to_string(paper.inadmissible) + " (point, group) pairs not admissible here (" +
                         paper.inadmissible_targets + "): no guarantee for those targets";
      rows.push_back(r);
    }
    // The union of the per-target optima: the baseline.
    {
      Row r;
      r.name = "union of per-target optimal plans";
      r.positions = int(own.positions.size());
      r.time = EqualErrorTime(OrderForMoveTime(own.positions, o.motion), o.motion, 1.0);
      rows.push_back(r);
    }
    // Joint plans: cold (an empty cache directory), then from the cache.
    const fs::path cache_dir = fs::temp_directory_path() / ("standcal-bench-plan-cache-" + std::to_string(getpid()));
    fs::remove_all(cache_dir);
    std::vector<std::string> timings;
    struct Computed {
      std::string what;
      int positions = 0;
      double worst_ratio = 1;
      Timing cold, warm;
    };
    std::vector<Computed> computed;
    std::vector<std::pair<double, Plan>> joint_plans;
    for (const double tol : {0.0, 0.05, 0.1}) {
      Plan cold, warm;
      PlanProvenance cold_how, warm_how;
      // A fresh planner each time: nothing kept in memory, only the directory.
      const Timing tc = Measure([&] { cold = JointPlanner({{cache_dir.string()}}).JointPlanAt(o, tol, &cold_how); });
      const Timing tw = Measure([&] { warm = JointPlanner({{cache_dir.string()}}).JointPlanAt(o, tol, &warm_how); });
      if (!cold.summary.ok || !warm.summary.ok) {
        std::printf("  joint plan at tolerance %g failed: %s / %s\n", tol, cold.summary.message.c_str(),
                    warm.summary.message.c_str());
        return 1;
      }
      {
        char what[80];
        std::snprintf(what, sizeof what, "joint plan, tolerance %g", tol);
        computed.push_back({what, int(cold.positions.size()), WorstRatio(cold), tc, tw});
      }
      // Tolerance 0.1: its computation time only (the rows above and the
      // accuracy choice below use tolerances 0 and 0.05).
      if (tol > 0.09) continue;
      Row r;
      char name[80];
      std::snprintf(name, sizeof name, "joint plan, tolerance %g", tol);
      r.name = name;
      r.positions = int(cold.positions.size());
      r.worst_ratio = WorstRatio(cold);
      r.time = EqualErrorTime(cold.positions, o.motion, r.worst_ratio);
      if (tol > 0) {
        char note[120];
        std::snprintf(note, sizeof note, "dwell x %.4f for equal errors; at the same dwell %.1f s",
                      std::max(r.worst_ratio, 1.0) * std::max(r.worst_ratio, 1.0), cold.run_time->total_s);
        r.note = note;
      }
      rows.push_back(r);
      char line[400];
      std::snprintf(line, sizeof line,
                    "  joint plan, tolerance %-4g computed (empty cache): %7.2f s wall, %7.2f s CPU; from the cache "
                    "(proof): %5.2f s wall, %5.2f s CPU (%.1fx faster); %s positions agree; cached plan %s",
                    tol, tc.wall_s, tc.cpu_s, tw.wall_s, tw.cpu_s, tc.wall_s / tw.wall_s,
                    cold.positions.size() == warm.positions.size() ? "the" : "NOT THE",
                    warm_how.from_cache ? "proved" : ("NOT USED: " + warm_how.note).c_str());
      timings.push_back(line);
      joint_plans.emplace_back(tol, std::move(cold));
    }
    fs::remove_all(cache_dir);
    std::string accuracy_line;
    {
      // The accuracy-driven choice for the union's errors at the setup's dwell.
      const double k = 4, s_white = 1e-4, rate = 100, dwell_min = 4, dwell_max = 30;
      const double characterisation_s = standcal::settings::AccuracyOptions{}.characterisation_s;
      auto sigma_of = [&](double dwell) { return k * s_white / std::sqrt(dwell * rate); };
      const standcal::planning::SigmaOfDwell sigma_of_run = [&](double dwell, double) { return sigma_of(dwell); };
      std::vector<standcal::planning::AccuracyRequirement> required;
      // Equal errors to 0.1 %: the union's σ·Σ|w| at the setup's dwell, with
      // room for the remainder (< 0.1 % of every bound, docs/estimator.md).
      for (const auto& t : own.targets)
        required.push_back({t.target.name, t.guaranteed_error * sigma_of(o.motion.dwell_s) * 1.001});
      const std::vector<double> ladder{4.0, 6.0, 8.0, 10.0, 15.0, 20.0, 30.0};
      std::vector<standcal::planning::AccuracyCandidate> candidates, ladder_only;
      for (const auto& [tol, plan] : joint_plans) {
        for (double dwell : ladder)
          candidates.push_back(
              standcal::planning::MakeAccuracyCandidate(plan, tol, o.motion, dwell, sigma_of_run, characterisation_s));
        ladder_only.insert(ladder_only.end(), candidates.end() - long(ladder.size()), candidates.end());
        if (auto best = standcal::planning::ShortestDwellCandidate(
                plan, tol, o.motion, required, {dwell_min, dwell_max, rate, ladder}, sigma_of_run, characterisation_s))
          candidates.push_back(std::move(*best));
      }
      auto run_time_of = [&](const standcal::planning::AccuracyCandidate& c) {
        for (const auto& [tol, plan] : joint_plans)
          if (tol == c.tolerance) {
            MotionOptions m = o.motion;
            m.dwell_s = c.dwell_s;
            return WithPerPositionTimes(*plan.run_time, m);
          }
        return RunTime{};
      };
      const auto choice =
          standcal::planning::ChooseAccuracyRun(required, std::move(candidates), k, "white noise model");
      const auto ladder_choice =
          standcal::planning::ChooseAccuracyRun(required, std::move(ladder_only), k, "white noise model");
      // The continuous optimum, independently of the code under test: every
      // plan scanned over the dwell in steps of 1 ms with the estimator's
      // prediction at σ(T); the first dwell meeting every requirement is that
      // plan's least bench time (it grows with the dwell).
      double optimum_s = INFINITY, optimum_dwell = NAN, optimum_tol = NAN;
      const Timing scan_time = Measure([&] {
        for (const auto& [tol, plan] : joint_plans)
          for (long ms = long(dwell_min * 1000); ms <= long(dwell_max * 1000); ++ms) {
            const double dwell = double(ms) / 1000;
            bool met = true;
            for (const auto& e : PredictGuaranteedErrors(plan, sigma_of(dwell)))
              for (const auto& r : required)
                if (r.name == e.name && !(e.total <= r.required)) met = false;
            if (!met) continue;
            MotionOptions m = o.motion;
            m.dwell_s = dwell;
            const double total = WithPerPositionTimes(*plan.run_time, m).total_s + characterisation_s;
            if (total < optimum_s) {
              optimum_s = total;
              optimum_dwell = dwell;
              optimum_tol = tol;
            }
            break;
          }
      });
      Row r;
      if (const auto* c = choice.Chosen()) {
        char name[80];
        std::snprintf(name, sizeof name, "accuracy choice: tol %g, dwell %.4g s", c->tolerance, c->dwell_s);
        r.name = name;
        r.positions = c->positions;
        r.time = run_time_of(*c);
        r.worst_ratio = 0;
        char note[200];
        std::snprintf(note, sizeof note,
                      "meets the union's errors at the setup's dwell (to 0.1 %%, remainder included); "
                      "+ %.0f s characterisation = %.1f s",
                      c->characterisation_s, c->bench_time_s);
        r.note = note;
        char line[600];
        const auto* l = ladder_choice.Chosen();
        std::snprintf(line, sizeof line,
                      "  accuracy choice / continuous optimum (characterisation %.0f s included): %.1f s / %.1f s = "
                      "%.4f (target <= 1.05); the optimum: tolerance %g, dwell %.3f s (an independent 1 ms scan, "
                      "%.1f s CPU); the ladder alone: dwell %g s, %.1f s = %.4f",
                      characterisation_s, c->bench_time_s, optimum_s, c->bench_time_s / optimum_s, optimum_tol,
                      optimum_dwell, scan_time.cpu_s, l ? l->dwell_s : NAN, l ? l->bench_time_s : NAN,
                      l ? l->bench_time_s / optimum_s : NAN);
        accuracy_line = line;
      } else {
        r.name = "accuracy choice: none";
        r.note = choice.message;
      }
      rows.push_back(r);
    }
    PrintRows(rows, rows[1].time.total_s, rows[0].time.total_s);
    if (!accuracy_line.empty()) std::printf("%s\n", accuracy_line.c_str());
    std::printf("  own optima on the full grid (fast solver): %.2f s wall, %.2f s CPU\n", own_time.wall_s,
                own_time.cpu_s);
    for (const auto& l : timings) std::printf("%s\n", l.c_str());
    // Computation times, cold, as ratios to Clp's per-target union in this run.
    std::printf("  %-52s %9s %11s %9s %9s %11s %11s\n", "computed cold (no plan cache)", "positions", "worst e/opt",
                "wall s", "CPU s", "vs Clp wall", "vs Clp CPU");
    auto line = [&](const std::string& what, int positions, double worst, const Timing& t) {
      std::printf("  %-52s %9d %11.7f %9.2f %9.2f %10.3fx %10.3fx\n", what.c_str(), positions, worst, t.wall_s, t.cpu_s,
                  t.wall_s / clp_time.wall_s, t.cpu_s / clp_time.cpu_s);
    };
    line("per-target union, --solver clp (the baseline)", int(clp_union.positions.size()), 1.0, clp_time);
    line("per-target union, fast solver", int(own.positions.size()), 1.0, own_time);
    const std::string search_name = std::string(", ") + ToString(o.joint.search) + " search";
    for (const auto& c : computed) line(c.what + search_name, c.positions, c.worst_ratio, c.cold);
    for (const auto& c : computed) line(c.what + ", from the cache (proof)", c.positions, c.worst_ratio, c.warm);
  }
  return 0;
}
