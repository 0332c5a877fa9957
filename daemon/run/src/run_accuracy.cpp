// Accuracy-driven run: see run_accuracy.hpp.
#include "run_accuracy.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "acquire.hpp"
#include "standcal/checks/noise_characterisation.hpp"
#include "standcal/checks/position_checks.hpp"
#include "standcal/estimator/predicted_errors.hpp"
#include "standcal/planning/accuracy_dwell.hpp"
#include "standcal/planning/accuracy_record.hpp"
#include "standcal/run/run_plan_source.hpp"

namespace standcal::run {

namespace {

namespace fs = std::filesystem;

// The block recorded for accuracy.characterisation_s at the stand's current
// position, on devices of its own (the run's devices are made later, in the
// run's directory). No move is commanded.
Result<checks::NoiseCharacterisation> CharacteriseBlock(RunSession& s) {
  const settings::DaemonConfig& c = s.config;
  const settings::AccuracyOptions& a = *c.accuracy;
  const fs::path dir = fs::path(s.context.data_dir) / ".noise-characterisation";
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir, ec);
  if (ec) return MakeError(Error::Code::kIo, "cannot create " + dir.string() + ": " + ec.message());
  if (!s.context.make_hardware) return MakeError(Error::Code::kInternal, "no device maker (RunContext::make_hardware)");
  auto made = s.context.make_hardware(c, dir.string());
  if (!made.ok()) return made.error();
  s.hardware = std::move(made).value();
  Result<Acquisition> acquired = MakeError(Error::Code::kInternal, "not acquired");
  if (Status st = ConnectHardware(s.hardware); !st.ok())
    acquired = st.error();
  else {
    s.Print("Characterising the block's noise: {:g} s at the stand's current position (no move)...\n",
            a.characterisation_s);
    acquired = Acquire(s, StandSeconds(a.characterisation_s), false);
  }
  s.hardware = Hardware{};
  fs::remove_all(dir, ec);
  if (!acquired.ok()) return acquired.error();
  // A warm-up at the start (power-on, the last move) is not the noise of a
  // settled dwell: the position checks' transient cut (the latest over the
  // three accelerometers) drops it, as every dwell's is dropped.
  const checks::PositionSeries& series = acquired->series;
  // The first quarter is always dropped: a power-on warm-up decaying over
  // seconds passes the cut's practical limits yet fakes a drift over the whole
  // recording (seen with the simulated block's warm-up, τ = 2 s).
  size_t first = size_t(double(series.accel[0].size()) * settings::AccuracyOptions::kCharacterisationSettleFraction);
  for (size_t p = 0; p < 3; ++p) {
    auto cut = checks::FindTransientCut(series.accel_t_s, series.accel[p], c.checks);
    if (cut.ok()) first = std::max(first, cut->first_kept);
  }
  std::array<std::vector<double>, 3> samples;
  for (size_t p = 0; p < 3; ++p)
    for (size_t i = first; i < series.accel[p].size(); ++i) samples[p].push_back(series.accel[p][i] / c.run.g_model);
  if (first > 0) {
    s.Log(store::EventLevel::kInfo,
          fmt::format("noise characterisation: the first {:.1f} s dropped (settle and transient cut)",
                      double(first) / c.block.sample_rate_hz));
  }
  // The resolution floor: half a count of the block's output, fractions of ĝ.
  const double floor = 0.5 * std::abs(c.block.scale) / c.run.g_model;
  return checks::CharacteriseNoise(samples, c.block.sample_rate_hz, a.dwell_s, floor);
}

}  // namespace

Status ChooseRunForAccuracy(RunSession& s, RunPlan& run) {
  settings::DaemonConfig& c = s.config;
  const settings::AccuracyOptions& a = *c.accuracy;
  // 1. A plan per tolerance; a plan file or the per-target union has one.
  std::vector<double> tolerances = a.tolerances;
  if (c.plan_from_file || !c.plan.joint.joint) tolerances = {c.plan_from_file ? 0.0 : c.plan.joint.tolerance};
  std::vector<estimator::Plan> plans;
  std::vector<std::string> provenance;
  for (double tol : tolerances) {
    settings::DaemonConfig ct = c;
    ct.plan.joint.tolerance = tol;
    std::string how = "from run.plan_file";
    estimator::Plan p;
    if (c.plan_from_file)
      p = *c.plan_from_file;
    else {
      s.Print("Computing the plan for tolerance {:g} ({}, grid step {:g}°/{:g}°)...\n", tol,
              estimator::ToString(c.plan.convention), c.plan.grid.alpha.step_deg, c.plan.grid.beta.step_deg);
      p = ComputeRunPlan(ct, s.context.data_dir, how);
    }
    if (!p.summary.ok) {
      return MakeError(Error::Code::kInvalidArgument,
                       "plan (tolerance " + std::to_string(tol) + "): " + p.summary.message);
    }
    OrderForRun(p, ct);
    plans.push_back(std::move(p));
    provenance.push_back(how);
  }
  // 2. The noise.
  Result<checks::NoiseCharacterisation> noise = CharacteriseBlock(s);
  if (!noise.ok()) {
    return MakeError(noise.error().code, "accuracy: the noise characterisation failed: " + noise.error().message);
  }
  s.Print("{}\n", noise->BriefReport());
  // 3. The candidates and the choice.
  std::vector<planning::AccuracyRequirement> requirements;
  for (const auto& t : plans.front().targets)
    if (auto r = a.RequiredFor(t.target.name)) requirements.push_back({t.target.name, *r});
  std::vector<planning::AccuracyCandidate> candidates;
  std::vector<size_t> plan_of;
  // Every candidate's bench time counts the characterisation's stand time.
  const planning::SigmaOfDwell sigma_of = [&](double dwell_s, double horizon_s) {
    return checks::GuaranteedSigmaAt(*noise, dwell_s, a.coverage, horizon_s);
  };
  const planning::DwellRange range{a.min_dwell_s, a.max_dwell_s, c.block.sample_rate_hz, a.dwell_s};
  for (size_t i = 0; i < plans.size(); ++i) {
    for (double dwell : a.dwell_s) {
      candidates.push_back(planning::MakeAccuracyCandidate(plans[i], tolerances[i], c.plan.motion, dwell, sigma_of,
                                                           a.characterisation_s));
      plan_of.push_back(i);
    }
    if (!a.ContinuousDwell()) continue;
    if (auto best = planning::ShortestDwellCandidate(plans[i], tolerances[i], c.plan.motion, requirements, range,
                                                     sigma_of, a.characterisation_s)) {
      candidates.push_back(std::move(*best));
      plan_of.push_back(i);
    }
  }
  planning::AccuracyChoice choice =
      planning::ChooseAccuracyRun(requirements, std::move(candidates), a.coverage, noise->BriefReport());
  s.Print("{}\n", choice.BriefReport());
  for (const std::string& line : choice.TableLines()) s.Print("{}\n", line);
  if (!choice.ok) {
    return MakeError(Error::Code::kInvalidArgument, choice.message + "; nothing was moved or stored");
  }
  const size_t k = plan_of[size_t(choice.chosen)];
  planning::ApplyAccuracyChoice(c, choice);
  run.plan = std::move(plans[k]);
  run.plan.options.sigma = c.plan.sigma;
  run.provenance = provenance[k];
  run.accuracy = std::move(choice);
  return OkStatus();
}

}  // namespace standcal::run
