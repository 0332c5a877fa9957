// bench_guarantee [--runs N] [--jobs J] [--seed S] [--sigma Σ] [--keep DIR]
//
// Monte Carlo validation of the guarantee (docs/estimator.md §Estimates from
// measurements): N blocks and stands drawn at random inside the a-priori
// bounds of config/demo.yaml (stand errors and mounting angles up to 0.0048
// rad, scale errors up to 5 %, asymmetries up to 1e-3, misalignments up to
// 0.005, biases up to 0.05 g, ĝ off by up to 6e-4, a random mounting Q for one
// run in four), each calibrated by the real `standcal run` against the
// simulator (10° grid, 6 s dwell, time scale 400). The truth is computed here
// from the drawn physical errors by an independent implementation of
// MODEL.md §8 (tests/support/reference_model.hpp), not read from the
// simulator. Prints: runs, completed, silent wrong (completed with any
// estimate or a-posteriori interval missing the truth — must be 0), refused
// (with their reasons), and the median and worst |error| / bound of the
// a-priori bounds and of the a-posteriori intervals. Not a test: a table for
// docs/estimator.md. --sigma (default: demo.yaml's 2e-5) tightens σ towards
// the block's noise (the mean of a 6 s dwell has ~4e-6 g of white noise), to
// stress the guarantee: runs may then be refused as inconsistent, never
// completed with a bound that misses.
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "support/reference_model.hpp"

namespace fs = std::filesystem;
namespace ref = standcal::reference;

namespace {

const char* kTargetNames[18] = {"kappa",     "dalpha_minus_alpha_star",
                                "epsilon",   "U11_plus",
                                "U11_minus", "U22_plus",
                                "U22_minus", "U33_plus",
                                "U33_minus", "Gamma21",
                                "Gamma31",   "Gamma32",
                                "theta3",    "theta2",
                                "theta1",    "w1",
                                "w2",        "w3"};

struct Job {
  int index = 0;
  ref::Block block;
  fs::path dir;
  pid_t pid = -1;
  int exit_code = -1;
};

YAML::Node Seq(const Eigen::Vector3d& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (int i = 0; i < 3; ++i) n.push_back(v(i));
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

void WriteConfig(const Job& job, uint64_t seed, double sigma) {
  YAML::Node c = YAML::LoadFile(std::string(STANDCAL_SOURCE_DIR) + "/config/demo.yaml");
  const ref::Block& b = job.block;
  c["grid"]["alpha"] = std::vector<double>{0, 360, 10};
  c["grid"]["beta"] = std::vector<double>{0, 360, 10};
  YAML::Node q(YAML::NodeType::Sequence);
  for (int r = 0; r < 3; ++r) q.push_back(Seq(b.Q.row(r).transpose()));
  c["mounting"]["Q"] = q;
  c["run"]["dwell_s"] = 6.0;
  // The runs' joint plans (a run's default) shared: runs with the same
  // mounting prove the cached plan instead of computing it again.
  c["store"]["plan_cache_dir"] = (job.dir.parent_path() / "plan-cache").string();
  if (sigma > 0) c["sigma"] = sigma;
  c["run"]["g_model"] = b.g_model;
  c["run"]["block_serial"] = "MC-" + std::to_string(job.index);
  YAML::Node sim = c["hardware"]["simulator"];
  sim["seed"] = seed;
  sim["time_scale"] = 400;
  sim["stand"]["kappa"] = b.kappa;
  sim["stand"]["alpha_star"] = b.alpha_star;
  sim["stand"]["epsilon"] = b.epsilon;
  sim["stand"]["dalpha"] = b.dalpha;
  sim["stand"]["dbeta"] = b.dbeta;
  sim["block"]["Q"] = q;
  sim["block"]["gamma_plus"] = Seq(b.gamma_plus);
  sim["block"]["gamma_minus"] = Seq(b.gamma_minus);
  sim["block"]["gamma_offdiag"]["21"] = b.gamma_off(1, 0);
  sim["block"]["gamma_offdiag"]["31"] = b.gamma_off(2, 0);
  sim["block"]["gamma_offdiag"]["32"] = b.gamma_off(2, 1);
  sim["block"]["vartheta"] = Seq(b.vartheta);
  sim["block"]["bias"] = Seq(b.bias);
  sim["gravity"]["g"] = b.g;
  sim["gravity"]["g_model"] = b.g_model;
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << c;
  std::ofstream(job.dir / "config.yaml") << out.c_str() << "\n";
}

pid_t Start(const Job& job) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string log = (job.dir / "log").string();
    if (!freopen(log.c_str(), "w", stdout) || !freopen(log.c_str(), "a", stderr)) _exit(127);
    const std::string config = (job.dir / "config.yaml").string(), data = (job.dir / "data").string();
    execl(STANDCAL_BINARY, STANDCAL_BINARY, "run", "--config", config.c_str(), "--data-dir", data.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The last logged error (standcal logs the reason a run ends with as "… error: …").
std::string LastError(const fs::path& file) {
  std::ifstream in(file);
  std::string line, last;
  while (std::getline(in, line))
    if (line.find(" error: ") != std::string::npos) last = line;
  return last;
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 200, jobs = 2;
  uint64_t seed = 12;
  std::string keep;
  double sigma = 0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--runs") && i + 1 < argc)
      runs = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--jobs") && i + 1 < argc)
      jobs = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc)
      seed = std::strtoull(argv[++i], nullptr, 10);
    else if (!std::strcmp(argv[i], "--keep") && i + 1 < argc)
      keep = argv[++i];
    else if (!std::strcmp(argv[i], "--sigma") && i + 1 < argc)
      sigma = std::atof(argv[++i]);
    else {
      std::fprintf(stderr, "usage: bench_guarantee [--runs N] [--jobs J] [--seed S] [--sigma S] [--keep DIR]\n");
      return 2;
    }
  }
  const fs::path root =
      keep.empty() ? fs::temp_directory_path() / ("standcal-mc-" + std::to_string(getpid())) : fs::path(keep);
  fs::create_directories(root);
  std::mt19937_64 rng(seed);
  std::vector<Job> all(runs);
  for (int i = 0; i < runs; ++i) {
    ref::Draw d;
    d.angle = 4.8e-3;
    d.scale = 0.05;
    d.asymmetry = 1e-3;
    d.misalignment = 5e-3;
    d.bias = 0.05;
    d.random_q = i % 4 == 3;
    d.g_error = 6e-4;
    all[i].index = i;
    all[i].block = ref::RandomBlock(rng, d);
    all[i].dir = root / ("run-" + std::to_string(i));
    fs::create_directories(all[i].dir);
    WriteConfig(all[i], seed * 1000 + uint64_t(i), sigma);
  }

  const auto t0 = std::chrono::steady_clock::now();
  size_t next = 0, running = 0, done = 0;
  std::map<pid_t, size_t> active;
  while (done < all.size()) {
    while (running < size_t(jobs) && next < all.size()) {
      all[next].pid = Start(all[next]);
      active[all[next].pid] = next;
      ++next;
      ++running;
    }
    int status = 0;
    const pid_t pid = wait(&status);
    if (pid < 0) break;
    auto it = active.find(pid);
    if (it == active.end()) continue;
    all[it->second].exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    active.erase(it);
    --running;
    ++done;
    if (done % 20 == 0) std::fprintf(stderr, "bench_guarantee: %zu of %zu runs done\n", done, all.size());
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  int completed = 0, silent_wrong = 0, refused = 0, other = 0;
  std::vector<double> prior_ratio, post_ratio, narrowing;
  double worst_prior = 0, worst_post = 0;
  std::map<std::string, int> reasons;
  for (const Job& job : all) {
    fs::path run;
    if (fs::exists(job.dir / "data"))
      for (const auto& e : fs::directory_iterator(job.dir / "data"))
        if (e.is_directory() && fs::exists(e.path() / "report.yaml")) run = e.path();
    if (job.exit_code != 0) {
      // "HH:MM:SS error: <reason>": group by the reason's first words, numbers dropped.
      std::string reason = LastError(job.dir / "log");
      if (const auto at = reason.find("error: "); at != std::string::npos) reason = reason.substr(at + 7);
      std::string key;
      for (char ch : reason.substr(0, 90))
        key += (std::isdigit(static_cast<unsigned char>(ch)) || ch == '.') ? '#' : ch;
      reasons[key]++;
      (job.exit_code == 1 ? refused : other)++;
      continue;
    }
    ++completed;
    const YAML::Node report = YAML::LoadFile((run / "report.yaml").string());
    const auto truth = ref::Targets(job.block);
    bool wrong = false;
    for (const auto& p : report["parameters"]) {
      const std::string name = p["name"].as<std::string>();
      int k = -1;
      for (int j = 0; j < 18; ++j)
        if (name == kTargetNames[j]) k = j;
      if (k < 0) continue;
      const double err = std::abs(p["estimate"].as<double>() - truth(k)) / p["guaranteed_error"].as<double>();
      prior_ratio.push_back(err);
      worst_prior = std::max(worst_prior, err);
      if (err > 1) wrong = true;
      if (p["a_posteriori"]) {
        const double h = p["a_posteriori"]["half_width"].as<double>();
        const double e2 = std::abs(p["a_posteriori"]["estimate"].as<double>() - truth(k)) / h;
        post_ratio.push_back(e2);
        worst_post = std::max(worst_post, e2);
        narrowing.push_back(1 - h / p["guaranteed_error"].as<double>());
        if (e2 > 1) wrong = true;
      } else {
        wrong = true;  // a completed run always has its intervals
      }
    }
    if (wrong) {
      ++silent_wrong;
      std::printf("SILENT WRONG: run %d (%s)\n", job.index, job.dir.c_str());
    }
  }
  std::printf("bench_guarantee: %d runs in %.0f s (%d at a time), seed %llu, sigma %s\n", runs, seconds, jobs,
              static_cast<unsigned long long>(seed), sigma > 0 ? std::to_string(sigma).c_str() : "2e-5 (demo)");
  std::printf("  completed                        %d\n", completed);
  std::printf("  silent wrong (must be 0)         %d\n", silent_wrong);
  std::printf("  refused with a reason (exit 1)   %d\n", refused);
  std::printf("  other exits                      %d\n", other);
  for (const auto& [r, n] : reasons) std::printf("    %3d x %s\n", n, r.c_str());
  std::printf("  |error| / a-priori bound         median %.3f  worst %.3f  (%zu estimates)\n", Median(prior_ratio),
              worst_prior, prior_ratio.size());
  std::printf("  |error| / a-posteriori half-width median %.3f  worst %.3f\n", Median(post_ratio), worst_post);
  std::printf("  a-posteriori narrower than a-priori by: median %.1f %%\n", 100 * Median(narrowing));
  if (keep.empty()) fs::remove_all(root);
  return silent_wrong == 0 ? 0 : 1;
}
