// bench_plan [STEP ...] [--no-clp] [--clp-max-step S] [--convention A1|A2]
//
// The whole 18-target plan of the paper's setup (config/paper-2022.yaml
// bounds, Q = I, A1) on each grid step given (default: 1 and 0.1 degrees),
// solved by the fast solver (`solver.kind: fast`, streaming over the grid) and
// by the Clp reference path (`--solver clp`: the admissible set built, the full
// LP, dual certificate) in the same run. Each solve runs in its own forked
// child so its peak memory (VmHWM) is its own. Clp is skipped on grids finer
// than --clp-max-step (default 0.5°): on the 0.1° grid it would need the
// 39-million-candidate set (~0.5 GB) plus a 78-million-column LP.
//
// Printed per grid: per-target value and time of both solvers, total wall time
// (admissibility + solve), peak memory, the ratio, value mismatches (> 1e-9
// relative) and the largest certificate gap.
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "standcal/estimator/guaranteed_solver.hpp"

using namespace standcal::estimator;
using Clock = std::chrono::steady_clock;

namespace {

double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

long PeakKiB() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atol(line.c_str() + 6);
  return -1;
}

struct Result {
  double total_seconds = 0, admissible_seconds = 0;
  long candidates = 0, peak_kib = 0;
  int optimal = 0;
  double value[18] = {}, seconds[18] = {}, gap[18] = {};
  int points[18] = {};
};

// Runs one solve in a child process; the result comes back through a pipe.
Result RunInChild(SolverKind kind, double step, Convention convention) {
  int fd[2];
  if (pipe(fd) != 0) std::abort();
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    Grid grid;
    grid.alpha.step_deg = grid.beta.step_deg = step;
    SignBounds bounds;
    bounds.v_max << 0.01356, 0, 0;
    bounds.u12 = 0.00408;
    bounds.u13 = bounds.u23 = 0.01764;
    SolverOptions options;
    options.kind = kind;
    Result r;
    GridSolveInfo info;
    const auto t0 = Clock::now();
    const auto solved =
        MakeSolver(options)->SolveGrid(grid, Eigen::Matrix3d::Identity(), bounds, Targets(convention), info);
    r.total_seconds = Since(t0);
    r.admissible_seconds = info.admissible_seconds;
    r.candidates = info.candidates;
    for (size_t k = 0; k < solved.size() && k < 18; ++k) {
      r.value[k] = solved[k].guaranteed_error;
      r.seconds[k] = solved[k].seconds;
      r.gap[k] = solved[k].optimality_gap;
      r.points[k] = int(solved[k].weights.size());
      r.optimal += solved[k].status == SolveStatus::kOptimal;
    }
    r.peak_kib = PeakKiB();
    if (write(fd[1], &r, sizeof r) != ssize_t(sizeof r)) _exit(1);
    _exit(0);
  }
  close(fd[1]);
  Result r;
  const ssize_t n = read(fd[0], &r, sizeof r);
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (n != ssize_t(sizeof r)) {
    std::fprintf(stderr, "bench_plan: the %s child failed (status %d)\n", ToString(kind), status);
    std::exit(1);
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> steps;
  bool clp = true;
  double clp_max_step = 0.5;
  Convention convention = Convention::kA1;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--no-clp"))
      clp = false;
    else if (!std::strcmp(argv[i], "--clp-max-step") && i + 1 < argc)
      clp_max_step = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--convention") && i + 1 < argc)
      convention = std::string(argv[++i]) == "A2" ? Convention::kA2 : Convention::kA1;
    else
      steps.push_back(std::atof(argv[i]));
  }
  if (steps.empty()) steps = {1.0, 0.1};
  const auto targets = Targets(convention);
  std::printf(
      "bench_plan: paper setup (Q = I, %s, paper-2022 bounds), one core per solve, each solve in "
      "its own process\n",
      ToString(convention));
  for (double step : steps) {
    const Result fast = RunInChild(SolverKind::kFast, step, convention);
    const bool with_clp = clp && step >= clp_max_step - 1e-12;
    Result ref;
    if (with_clp) ref = RunInChild(SolverKind::kClp, step, convention);
    std::printf("\n== grid %g deg: %ld admissible candidates ==\n", step, fast.candidates);
    std::printf("%-24s %14s %8s %10s", "target", "fast value", "points", "fast s");
    if (with_clp) std::printf(" %14s %10s %8s", "Clp value", "Clp s", "rel diff");
    std::printf("\n");
    int mismatches = 0;
    double max_gap = 0, max_rel = 0;
    for (size_t k = 0; k < targets.size(); ++k) {
      max_gap = std::max(max_gap, fast.gap[k]);
      std::printf("%-24s %14.10f %8d %10.4f", targets[k].name.c_str(), fast.value[k], fast.points[k], fast.seconds[k]);
      if (with_clp) {
        const double rel = std::abs(fast.value[k] - ref.value[k]) / ref.value[k];
        max_rel = std::max(max_rel, rel);
        mismatches += rel > 1e-9;
        std::printf(" %14.10f %10.4f %8.1e", ref.value[k], ref.seconds[k], rel);
      }
      std::printf("\n");
    }
    std::printf(
        "fast: %d/18 certified optimal, max certificate gap %.1e; total %.3f s (admissibility %.3f s, "
        "solve %.3f s, %.4f s/target); peak memory %.1f MiB\n",
        fast.optimal, max_gap, fast.total_seconds, fast.admissible_seconds,
        fast.total_seconds - fast.admissible_seconds, fast.total_seconds / 18, fast.peak_kib / 1024.0);
    if (with_clp)
      std::printf(
          "Clp:  %d/18 certified optimal; total %.3f s (admissible set %.3f s, solve %.3f s, %.4f s/target); "
          "peak memory %.1f MiB\nratio Clp/fast total time %.1fx; %d value mismatches (> 1e-9 rel), "
          "max rel diff %.1e\n",
          ref.optimal, ref.total_seconds, ref.admissible_seconds, ref.total_seconds - ref.admissible_seconds,
          ref.total_seconds / 18, ref.peak_kib / 1024.0, ref.total_seconds / fast.total_seconds, mismatches, max_rel);
    else
      std::printf("Clp: not run on this grid (finer than --clp-max-step %g deg)\n", clp_max_step);
    std::fflush(stdout);
  }
  return 0;
}
