#include "standcal/calibration/parameter.hpp"

namespace standcal::calibration {

const char* ToString(ParameterRole role) {
  switch (role) {
    case ParameterRole::kScaleFactor:
      return "scale factor";
    case ParameterRole::kMisalignment:
      return "misalignment";
    case ParameterRole::kBias:
      return "bias";
    case ParameterRole::kMounting:
      return "mounting angle";
    case ParameterRole::kStand:
      return "stand error";
  }
  return "?";
}

const std::vector<ParameterSpec>& ParameterSpecs() {
  using R = ParameterRole;
  // MODEL.md §3; order and names as estimator::Targets.
  static const std::vector<ParameterSpec> specs = {
      {"kappa", "rad", R::kStand, -1, -1, false},
      {"dalpha_minus_alpha_star", "rad", R::kStand, -1, -1, false},
      {"epsilon", "rad", R::kStand, -1, -1, false},
      {"U11_plus", "1", R::kScaleFactor, 0, 0, true},
      {"U11_minus", "1", R::kScaleFactor, 0, 0, false},
      {"U22_plus", "1", R::kScaleFactor, 1, 1, true},
      {"U22_minus", "1", R::kScaleFactor, 1, 1, false},
      {"U33_plus", "1", R::kScaleFactor, 2, 2, true},
      {"U33_minus", "1", R::kScaleFactor, 2, 2, false},
      {"Gamma21", "1", R::kMisalignment, 1, 0, false},
      {"Gamma31", "1", R::kMisalignment, 2, 0, false},
      {"Gamma32", "1", R::kMisalignment, 2, 1, false},
      {"theta3", "rad", R::kMounting, -1, -1, false},
      {"theta2", "rad", R::kMounting, -1, -1, false},
      {"theta1", "rad", R::kMounting, -1, -1, false},
      {"w1", "g", R::kBias, 0, -1, false},
      {"w2", "g", R::kBias, 1, -1, false},
      {"w3", "g", R::kBias, 2, -1, false},
  };
  return specs;
}

const ParameterSpec* FindParameterSpec(const std::string& name) {
  for (const ParameterSpec& s : ParameterSpecs())
    if (name == s.name) return &s;
  return nullptr;
}

}  // namespace standcal::calibration
