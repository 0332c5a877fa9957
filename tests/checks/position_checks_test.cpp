#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <random>

#include "standcal/checks/position_checks.hpp"
#include "standcal/config/section.hpp"

using namespace standcal;
using namespace standcal::settings;
using namespace standcal::checks;

namespace {

constexpr double kG = 9.80665;

// 100 Hz for `seconds`, value = f(t) + white noise of std dev `noise`.
struct Series {
  std::vector<double> t, v;
};
template <typename F>
Series Make(double seconds, double rate_hz, double noise, F f, unsigned seed = 7) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  Series s;
  const int count = static_cast<int>(seconds * rate_hz);
  for (int i = 0; i < count; ++i) {
    const double t = i / rate_hz;
    s.t.push_back(t);
    s.v.push_back(f(t) + (noise > 0 ? n(rng) : 0.0));
  }
  return s;
}

// A good dwell: steady angles, three accelerometers with white noise.
PositionSeries GoodDwell(double alpha = 90, double beta = 180) {
  PositionSeries p;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> angle_noise(0.0, 1e-5), accel_noise(0.0, 2e-5);
  for (int i = 0; i < 30; ++i) {
    p.angle_t_s.push_back(i * 1.0);
    p.alpha_deg.push_back(alpha + angle_noise(rng));
    p.beta_deg.push_back(beta + angle_noise(rng));
  }
  for (int i = 0; i < 3000; ++i) {
    p.accel_t_s.push_back(i * 0.01);
    p.accel[0].push_back(0.0 + accel_noise(rng));
    p.accel[1].push_back(-kG + accel_noise(rng));
    p.accel[2].push_back(0.001 + accel_noise(rng));
    p.temperature_c.push_back(25.0 + 0.001 * i);
  }
  return p;
}

bool AnyContains(const std::vector<std::string>& lines, const std::string& needle) {
  for (const auto& l : lines)
    if (l.find(needle) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE("ComputeStats: exact line gives its slope, mean and spread") {
  std::vector<double> t, v;
  for (int i = 0; i < 10; ++i) {
    t.push_back(i);
    v.push_back(3.0 + 0.5 * i);
  }
  Result<SeriesStats> s = ComputeStats(t, v);
  REQUIRE(s.ok());
  CHECK(s->count == 10);
  CHECK(s->mean == Approx(5.25));
  CHECK(s->slope == Approx(0.5));
  CHECK(s->slope_stderr == Approx(0.0).margin(1e-12));
  CHECK(s->spread == Approx(0.5 * std::sqrt(82.5 / 9.0)));  // Σ(t−4.5)² = 82.5
  CHECK(s->duration() == Approx(9.0));
}

TEST_CASE("ComputeStats: keeps precision on large offsets with tiny variations") {
  // 9.80665 ± 1e-7: naive Σv² − n·mean² would lose these digits.
  std::vector<double> t, v;
  for (int i = 0; i < 1000; ++i) {
    t.push_back(i * 0.01);
    v.push_back(kG + ((i % 2) ? 1e-7 : -1e-7));
  }
  Result<SeriesStats> s = ComputeStats(t, v);
  REQUIRE(s.ok());
  CHECK(s->spread == Approx(1e-7).epsilon(1e-3));
  CHECK(std::abs(s->slope) < 1e-9);
}

TEST_CASE("ComputeStats: malformed input is an error, short input leaves NaN") {
  std::vector<double> t{0, 1, 2}, v{1, 2};
  Result<SeriesStats> bad = ComputeStats(t, v);
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().code == Error::Code::kInvalidArgument);

  std::vector<double> t2{0, 1}, v2{1, 2};
  Result<SeriesStats> two = ComputeStats(t2, v2);
  REQUIRE(two.ok());
  CHECK(two->slope == Approx(1.0));
  CHECK(std::isnan(two->slope_stderr));

  std::vector<double> t3{0, 1, 2}, v3{1, NAN, 2};
  CHECK_FALSE(ComputeStats(t3, v3).ok());
}

TEST_CASE("HasSignificantTrend needs both a large slope and statistical significance") {
  SeriesStats s;
  s.slope = 1e-4;
  s.slope_stderr = 1e-4;  // 1σ: not significant
  CHECK_FALSE(HasSignificantTrend(s, 1e-6, 3.0));
  s.slope_stderr = 1e-6;  // 100σ and above the limit
  CHECK(HasSignificantTrend(s, 1e-6, 3.0));
  CHECK_FALSE(HasSignificantTrend(s, 1e-3, 3.0));  // significant but below the limit
}

TEST_CASE("FindTransientCut: white noise needs no cut") {
  CheckOptions o;
  Series s = Make(30, 100, 2e-5, [](double) { return kG; });
  Result<TransientCut> cut = FindTransientCut(s.t, s.v, o);
  REQUIRE(cut.ok());
  CHECK(cut->found);
  CHECK(cut->first_kept == 0);
  CHECK(cut->cut_s == 0.0);
  CHECK(cut->kept.count == s.t.size());
}

TEST_CASE("FindTransientCut: drops an exponential thermal transient") {
  // 60 s at 100 Hz, a 5e-4 transient decaying with τ = 5 s, noise 1e-5.
  CheckOptions o;
  o.accel_trend_max = 2e-7;
  o.accel_mean_stability_max = 2e-6;
  o.transient_max_fraction = 0.7;
  const double A = 5e-4, tau = 5;
  Series s = Make(60, 100, 1e-5, [&](double t) { return kG + A * std::exp(-t / tau); });
  Result<TransientCut> cut = FindTransientCut(s.t, s.v, o);
  REQUIRE(cut.ok());
  REQUIRE(cut->found);
  // Early enough to keep most data, late enough that the transient is gone.
  CHECK(cut->cut_s > 10.0);
  CHECK(cut->cut_s < 40.0);
  CHECK(std::abs(cut->kept.mean - kG) < 3e-6);
  // The whole-dwell mean is biased by A·τ/60 ≈ 4e-5: the cut matters.
  Result<SeriesStats> full = ComputeStats(s.t, s.v);
  REQUIRE(full.ok());
  CHECK(std::abs(full->mean - kG) > 3e-5);
  CHECK(cut->kept.count == s.t.size() - cut->first_kept);
}

TEST_CASE("FindTransientCut: a drift that never settles is not found") {
  CheckOptions o;
  o.accel_trend_max = 1e-7;
  Series s = Make(30, 100, 1e-6, [](double t) { return kG + 1e-5 * t; });
  Result<TransientCut> cut = FindTransientCut(s.t, s.v, o);
  REQUIRE(cut.ok());
  CHECK_FALSE(cut->found);
  // It stopped at the transient_max_fraction limit: 0.5 of the dwell.
  CHECK(cut->cut_s == Approx(15.0).margin(0.02));
  CHECK(cut->kept.slope == Approx(1e-5).epsilon(0.01));
}

TEST_CASE("CheckPosition: a good dwell passes with the statistics filled in") {
  CheckOptions o;
  Result<PositionCheckResult> r = CheckPosition(GoodDwell(), o);
  REQUIRE(r.ok());
  INFO((r->failures.empty() ? "" : r->failures.front()));
  CHECK(r->passed);
  CHECK(r->failures.empty());
  CHECK(r->alpha.mean == Approx(90).margin(1e-4));
  CHECK(r->beta.count == 30);
  CHECK(r->accel[1].mean() == Approx(-kG).margin(1e-5));
  CHECK(r->accel[1].cut.found);
  CHECK(r->accel[1].full.count == 3000);
  CHECK(r->temperature_mean_c == Approx(25.0 + 0.001 * 2999 / 2));
}

TEST_CASE("CheckPosition: angle spread and angle creep fail with reasons") {
  CheckOptions o;
  PositionSeries noisy = GoodDwell();
  for (std::size_t i = 0; i < noisy.alpha_deg.size(); ++i) noisy.alpha_deg[i] += (i % 2 ? 0.01 : -0.01);
  Result<PositionCheckResult> r = CheckPosition(noisy, o);
  REQUIRE(r.ok());
  CHECK_FALSE(r->passed);
  CHECK(AnyContains(r->failures, "alpha: spread"));
  CHECK(AnyContains(r->failures, "angle_spread_max_deg"));

  PositionSeries creeping = GoodDwell();
  for (std::size_t i = 0; i < creeping.beta_deg.size(); ++i)
    creeping.beta_deg[i] += 1e-4 * creeping.angle_t_s[i];  // 1e-4 °/s: the stand is creeping
  r = CheckPosition(creeping, o);
  REQUIRE(r.ok());
  CHECK_FALSE(r->passed);
  CHECK(AnyContains(r->failures, "beta: trend"));
  CHECK_FALSE(AnyContains(r->failures, "alpha"));
}

TEST_CASE("CheckPosition: readings either side of 0°/360° are not a 360° spread") {
  CheckOptions o;
  PositionSeries p = GoodDwell(0.0, 360.0);
  for (std::size_t i = 0; i < p.alpha_deg.size(); ++i) {
    p.alpha_deg[i] = (i % 2) ? 359.99998 : 0.00002;
    p.beta_deg[i] = (i % 2) ? 0.00001 : 359.99999;
  }
  Result<PositionCheckResult> r = CheckPosition(p, o);
  REQUIRE(r.ok());
  CHECK(r->passed);
  CHECK(r->alpha.spread < 1e-4);
  CHECK(std::remainder(r->alpha.mean, 360.0) == Approx(0).margin(1e-4));
}

TEST_CASE("CheckPosition: too few samples and a noisy accelerometer fail") {
  CheckOptions o;
  PositionSeries p = GoodDwell();
  p.accel_t_s.resize(100);
  for (auto& ch : p.accel) ch.resize(100);
  p.temperature_c.resize(100);
  Result<PositionCheckResult> r = CheckPosition(p, o);
  REQUIRE(r.ok());
  CHECK_FALSE(r->passed);
  CHECK(AnyContains(r->failures, "accelerometer 1: 100 samples kept < min_samples 200"));

  PositionSeries noisy = GoodDwell();
  std::mt19937_64 rng(3);
  std::normal_distribution<double> big(0.0, 5e-3);
  for (double& v : noisy.accel[2]) v += big(rng);
  o.accel_mean_stability_max = 1.0;  // isolate the spread check
  r = CheckPosition(noisy, o);
  REQUIRE(r.ok());
  CHECK_FALSE(r->passed);
  CHECK(AnyContains(r->failures, "accelerometer 3: spread"));
  CHECK_FALSE(AnyContains(r->failures, "accelerometer 1"));
}

TEST_CASE("CheckPosition: malformed series are errors, not failures") {
  PositionSeries p = GoodDwell();
  p.alpha_deg.pop_back();
  CHECK_FALSE(CheckPosition(p, CheckOptions{}).ok());
  PositionSeries q = GoodDwell();
  std::swap(q.accel_t_s[10], q.accel_t_s[20]);
  Result<PositionCheckResult> r = CheckPosition(q, CheckOptions{});
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().message.find("time decreases") != std::string::npos);
}

TEST_CASE("MakePositionSeries converts driver samples to seconds since the origin") {
  using namespace std::chrono;
  const auto origin = steady_clock::now();
  std::vector<drivers::EncoderReading> angles(2);
  angles[0].angles = {10, 20};
  angles[0].time = origin + milliseconds(500);
  angles[1].angles = {10.001, 20.002};
  angles[1].time = origin + milliseconds(1500);
  std::vector<drivers::BlockSample> samples(1);
  samples[0].reading = {1, 2, 3};
  samples[0].temperature_c = 30;
  samples[0].time = origin + milliseconds(250);
  PositionSeries s = MakePositionSeries(angles, samples, origin);
  REQUIRE(s.angle_t_s.size() == 2);
  CHECK(s.angle_t_s[1] == Approx(1.5));
  CHECK(s.beta_deg[1] == 20.002);
  CHECK(s.accel_t_s[0] == Approx(0.25));
  CHECK(s.accel[2][0] == 3);
  CHECK(s.temperature_c[0] == 30);
}

TEST_CASE("CheckOptions: YAML overrides defaults - typos and bad values are rejected") {
  auto root = config::Section::LoadString(
      "checks:\n  angle_spread_max_deg: 0.002\n  min_samples: 500\n  transient_max_fraction: 0.3\n", "test.yaml");
  CheckOptions o = CheckOptions::FromYaml(root.Child("checks"));
  CHECK(o.angle_spread_max_deg == 0.002);
  CHECK(o.min_samples == 500);
  CHECK(o.transient_max_fraction == 0.3);
  CHECK(o.accel_trend_max == CheckOptions{}.accel_trend_max);
  CHECK(o.Validate().ok());

  auto typo = config::Section::LoadString("checks:\n  angle_sprad_max_deg: 1\n", "test.yaml");
  CHECK_THROWS_AS(CheckOptions::FromYaml(typo.Child("checks")), config::ConfigError);
  auto bad = config::Section::LoadString("checks:\n  transient_max_fraction: 1.5\n", "test.yaml");
  CHECK_THROWS_AS(CheckOptions::FromYaml(bad.Child("checks")), config::ConfigError);

  // The losses a dwell tolerates (docs/daemon.md §1, "Lost samples").
  CHECK(o.max_missing_fraction == 0.01);
  CHECK(o.max_gap_samples == 10);
  auto losses = config::Section::LoadString("checks: {max_missing_fraction: 0, max_gap_samples: 0}\n", "test.yaml");
  const CheckOptions strict = CheckOptions::FromYaml(losses.Child("checks"));
  CHECK(strict.max_missing_fraction == 0);
  CHECK(strict.max_gap_samples == 0);
  for (const char* yaml : {"checks: {max_missing_fraction: 0.6}\n", "checks: {max_gap_samples: -1}\n"}) {
    INFO(yaml);
    try {
      (void)CheckOptions::FromYaml(config::Section::LoadString(yaml, "test.yaml").Child("checks"));
      FAIL("accepted");
    } catch (const config::ConfigError& e) {
      CHECK_THAT(e.what(), Catch::Contains("test.yaml") && Catch::Contains("checks.max_"));
    }
  }

  CheckOptions manual;
  manual.min_samples = 2;
  CHECK_FALSE(manual.Validate().ok());
  manual = CheckOptions{};
  manual.accel_spread_max = -1;
  CHECK(manual.Validate().error().message.find("accel_spread_max") != std::string::npos);
}

// The block-settle step compares consecutive window means; a decaying
// transient must keep it "not settled" until its change per window is below
// the limit, and a NaN must never count as settled.
TEST_CASE("CompareSettleWindows: settled only when every accelerometer changed by at most the limit") {
  const double limit = 0.25 * 2e-5 * kG;  // 0.25 sigma·g, as in the campaign
  auto step = CompareSettleWindows({1.0, 2.0, 3.0}, {1.0 + limit / 2, 2.0 - limit / 2, 3.0}, limit);
  CHECK(step.settled);
  step = CompareSettleWindows({1.0, 2.0, 3.0}, {1.0, 2.0, 3.0 - 1.01 * limit}, limit);
  CHECK_FALSE(step.settled);
  CHECK(step.worst == 2);
  CHECK(step.change == Approx(-1.01 * limit));
  step = CompareSettleWindows({1.0, 2.0, 3.0}, {1.0, std::nan(""), 3.0}, limit);
  CHECK_FALSE(step.settled);
  CHECK(step.worst == 1);

  // Windows of 10 s over r·e^(−t/τ), τ = 6 s, r = 20 mm/s² at the move: the
  // test must not pass until the residual is a fraction of sigma·g.
  const double tau = 6, r0 = 0.02, w = 10;
  auto window_mean = [&](double t0) { return r0 * tau / w * (std::exp(-t0 / tau) - std::exp(-(t0 + w) / tau)); };
  double t = 40;  // block_settle_min_s
  std::array<double, 3> prev{window_mean(t), 0, 0};
  t += w;
  while (true) {
    const std::array<double, 3> cur{window_mean(t), 0, 0};
    t += w;
    if (CompareSettleWindows(prev, cur, limit).settled) break;
    prev = cur;
    REQUIRE(t < 1000);
  }
  const double residual = r0 * std::exp(-t / tau);  // what is left when the dwell starts
  CHECK(residual < 0.5 * 2e-5 * kG);
}

TEST_CASE("AngleCoverageProblem: encoder readings must bracket the samples used, without long gaps") {
  // Readings every 0.2 s over a 4 s dwell whose samples are used from 1 s on.
  std::vector<double> t;
  for (int i = 0; i <= 20; ++i) t.push_back(0.2 * i);
  CHECK(AngleCoverageProblem(t, 1.0, 4.0, 0.8) == "");
  SECTION("readings that start late (the host fell behind the stream) leave the start uncovered") {
    std::vector<double> late(t.begin() + 10, t.end());  // from 2.0 s
    const std::string why = AngleCoverageProblem(late, 1.0, 4.0, 0.8);
    CHECK(why.find("first encoder reading is 1 s after the start") != std::string::npos);
    // ...but are enough when the samples used start later too.
    CHECK(AngleCoverageProblem(late, 1.5, 4.0, 0.8) == "");
  }
  SECTION("readings that stop early leave the end uncovered") {
    std::vector<double> early(t.begin(), t.begin() + 14);  // to 2.6 s
    CHECK(AngleCoverageProblem(early, 1.0, 4.0, 0.8).find("last encoder reading is 1.4 s before the end") !=
          std::string::npos);
  }
  SECTION("a gap inside the window fails; the same gap before the window does not") {
    std::vector<double> gap;
    for (double x : t)
      if (x < 1.9 || x > 2.9) gap.push_back(x);  // 1.8 → 3.0
    CHECK(AngleCoverageProblem(gap, 1.0, 4.0, 0.8).find("no encoder reading for 1.2 s at 1.8 s") != std::string::npos);
    CHECK(AngleCoverageProblem(gap, 1.0, 4.0, 1.3) == "");
    std::vector<double> before;
    for (double x : t)
      if (x < 0.1 || x > 0.7) before.push_back(x);  // 0 → 0.8, before the window at 1 s
    CHECK(AngleCoverageProblem(before, 1.0, 4.0, 0.5) == "");
  }
  CHECK(AngleCoverageProblem({}, 1.0, 4.0, 0.8) == "no encoder readings");
}
