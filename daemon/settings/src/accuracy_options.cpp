// `accuracy:`: see accuracy_options.hpp.
#include "standcal/settings/accuracy_options.hpp"

#include <algorithm>
#include <cmath>

#include "standcal/estimator/model.hpp"

namespace standcal::settings {

const std::vector<std::string>& AccuracyGroups() {
  static const std::vector<std::string> g = {"stand_angles", "scale_factors", "misalignments", "biases"};
  return g;
}

std::string AccuracyGroupOf(const std::string& n) {
  if (n == "kappa" || n == "dalpha_minus_alpha_star" || n == "epsilon" || n == "theta1" || n == "theta2" ||
      n == "theta3")
    return "stand_angles";
  if (n.rfind("U", 0) == 0) return "scale_factors";
  if (n.rfind("Gamma", 0) == 0) return "misalignments";
  if (n == "w1" || n == "w2" || n == "w3") return "biases";
  return "";
}

std::optional<double> AccuracyOptions::RequiredFor(const std::string& name) const {
  if (auto it = parameters.find(name); it != parameters.end()) return it->second;
  if (auto it = groups.find(AccuracyGroupOf(name)); it != groups.end()) return it->second;
  return std::nullopt;
}

Status AccuracyOptions::Validate() const {
  if (groups.empty() && parameters.empty())
    return InvalidArgument(
        "at least one required guaranteed error: a group (stand_angles, scale_factors, misalignments, biases) "
        "or a parameter by name (e.g. U11_plus)");
  for (const auto& [k, v] : groups)
    if (!(v > 0) || !std::isfinite(v)) return InvalidArgument(k + " must be a positive number");
  for (const auto& [k, v] : parameters)
    if (!(v > 0) || !std::isfinite(v)) return InvalidArgument(k + " must be a positive number");
  if (!(coverage >= 1 && coverage <= 10)) return InvalidArgument("coverage must be in [1, 10]");
  if (tolerances.empty()) return InvalidArgument("tolerances must list at least one tolerance");
  for (double t : tolerances)
    if (!(t >= 0 && t <= 1)) return InvalidArgument("tolerances must be in [0, 1]");
  for (double d : dwell_s)
    if (!(d > 0)) return InvalidArgument("dwell_s must be positive");
  if (!(characterisation_s > 0)) return InvalidArgument("characterisation_s must be positive");
  return OkStatus();
}

AccuracyOptions AccuracyOptions::FromYaml(const config::Section& s) {
  AccuracyOptions o;
  std::vector<std::string> names;
  for (const auto& t : estimator::Targets(estimator::Convention::kA1)) names.push_back(t.name);
  std::string allowed =
      "coverage, dwell_s, continuous_dwell, tolerances, characterisation_s, a group (stand_angles, scale_factors, "
      "misalignments, biases) or a parameter (";
  for (size_t i = 0; i < names.size(); ++i) allowed += (i ? ", " : "") + names[i];
  allowed += ")";
  if (!s.node().IsMap()) s.Fail("", "a mapping of " + allowed);
  for (const auto& kv : s.node()) {
    const std::string key = kv.first.as<std::string>();
    const auto& groups = AccuracyGroups();
    const bool group = std::find(groups.begin(), groups.end(), key) != groups.end();
    bool parameter = false;
    for (const auto& n : names) parameter = parameter || n == key;
    if (group)
      o.groups[key] = s.Number(key, std::nullopt, 1e-15, 1.0);
    else if (parameter)
      o.parameters[key] = s.Number(key, std::nullopt, 1e-15, 1.0);
    else if (key == "coverage")
      o.coverage = s.Number(key, o.coverage, 1.0, 10.0);
    else if (key == "dwell_s") {
      o.dwell_s = s.Numbers(key, 0);
      o.dwell_s_given = true;
    } else if (key == "continuous_dwell")
      o.continuous_dwell = s.Boolean(key);
    else if (key == "tolerances")
      o.tolerances = s.Numbers(key, 0);
    else if (key == "characterisation_s")
      o.characterisation_s = s.Number(key, o.characterisation_s, 1.0, 86400.0);
    else
      s.Fail(key, "unknown key; allowed: " + allowed);
  }
  for (double d : o.dwell_s)
    if (!(d >= 0.01 && d <= 36000)) s.Fail("dwell_s", "dwells in stand seconds, each in [0.01, 36000]");
  for (double t : o.tolerances)
    if (!(t >= 0 && t <= 1)) s.Fail("tolerances", "joint-plan tolerances, each in [0, 1] (e.g. [0, 0.05, 0.1])");
  if (Status v = o.Validate(); !v) s.Fail("", v.error().message);
  return o;
}

}  // namespace standcal::settings
