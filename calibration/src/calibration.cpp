#include "standcal/calibration/calibration.hpp"

#include <cmath>
#include <cstdio>

namespace standcal::calibration {

namespace {

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string CheckParameter(const ParameterValue& p, const ParameterSpec& spec) {
  const std::string where = "parameter " + p.name + ": ";
  if (p.unit != spec.unit) return where + "unit '" + p.unit + "', expected '" + spec.unit + "'";
  if (!std::isfinite(p.estimate)) return where + "estimate " + Num(p.estimate) + " is not a finite number";
  if (!std::isfinite(p.guaranteed_error) || p.guaranteed_error < 0)
    return where + "guaranteed_error " + Num(p.guaranteed_error) +
           " is not a finite number >= 0 (a calibration without its bounds cannot be stood behind)";
  if (p.a_posteriori) {
    if (!std::isfinite(p.a_posteriori->estimate))
      return where + "a_posteriori.estimate " + Num(p.a_posteriori->estimate) + " is not a finite number";
    if (!std::isfinite(p.a_posteriori->half_width) || p.a_posteriori->half_width < 0)
      return where + "a_posteriori.half_width " + Num(p.a_posteriori->half_width) + " is not a finite number >= 0";
  }
  return "";
}

}  // namespace

SignPattern SignPatternOf(const Eigen::Vector3d& v) {
  SignPattern s = 0;
  for (int p = 0; p < 3; ++p)
    if (v(p) < 0) s |= 1 << p;
  return s;
}

std::string SignPatternKey(SignPattern s) {
  std::string key = "+++";
  for (int p = 0; p < 3; ++p)
    if (s & (1 << p)) key[p] = '-';
  return key;
}

std::optional<SignPattern> SignPatternFromKey(const std::string& key) {
  if (key.size() != 3) return std::nullopt;
  SignPattern s = 0;
  for (int p = 0; p < 3; ++p) {
    if (key[p] == '-')
      s |= 1 << p;
    else if (key[p] != '+')
      return std::nullopt;
  }
  return s;
}

Eigen::Matrix3d BlockModel::Matrix(SignPattern s) const {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity() + misalignment;
  for (int p = 0; p < 3; ++p) m(p, p) += (s & (1 << p)) ? scale_minus(p) : scale_plus(p);
  return m;
}

Eigen::Matrix3d BlockModel::MatrixError(SignPattern s) const {
  Eigen::Matrix3d e = misalignment_error;
  for (int p = 0; p < 3; ++p) e(p, p) = (s & (1 << p)) ? scale_minus_error(p) : scale_plus_error(p);
  return e;
}

const ParameterValue* Calibration::Find(const std::string& name) const {
  for (const ParameterValue& p : parameters)
    if (p.name == name) return &p;
  return nullptr;
}

std::string Calibration::FrameDescription() const {
  if (metadata.convention == "A2")
    return "A2: the orthogonal frame in which the misalignment matrix is symmetric "
           "(it lies between the accelerometers' sensitive axes)";
  return "A1: axis 1 along accelerometer 1's sensitive axis, axis 2 in the plane of "
         "accelerometers 1 and 2, axis 3 completing a right-handed frame (misalignment "
         "matrix lower-triangular)";
}

std::vector<std::string> Calibration::NotDetermined() const {
  return {
      "the split of scale factor and gravity error: 1 + U_pp = (g/ĝ)(1 + Γ_pp) with the "
      "unknown local g, so the compensated specific force reads ĝ (g_model) for gravity, "
      "whatever g is; use a known g to rescale",
      "the block frame's orientation relative to anything outside the block: the frame is "
      "defined by the block's own axes (" +
          FrameDescription() + ")",
      "the split between the stand's inner-angle error Δβ and the mounting angles: only "
      "θ = ϑ − Δβ·Q e₃ is determined, so theta1..3 describe the mounting up to Δβ",
      "the split of the outer-angle error Δα and the inner-axis tilt α*: only Δα − α*",
      "anything outside the model r = (I + Γ±) f + b: temperature dependence (the run "
      "holds one temperature), drift after the run, nonlinearity beyond the sign-dependent "
      "scale factors, dynamic errors",
  };
}

CalibrationResult BuildCalibration(const CalibrationInput& input) {
  CalibrationResult out;
  const CalibrationMetadata& m = input.metadata;
  if (m.convention != "A1" && m.convention != "A2")
    return {std::nullopt, "convention '" + m.convention + "': expected A1 or A2"};
  if (!std::isfinite(m.g_model) || m.g_model <= 0)
    return {std::nullopt, "g_model " + Num(m.g_model) + ": expected a finite number > 0"};
  if (m.reading_unit != "m/s2" && m.reading_unit != "g" && m.reading_unit != "counts")
    return {std::nullopt, "reading unit '" + m.reading_unit + "': expected m/s2, g or counts"};
  if (!std::isfinite(m.counts_scale) || m.counts_scale <= 0)
    return {std::nullopt, "counts_scale " + Num(m.counts_scale) + ": expected a finite number > 0"};
  if (m.reading_unit == "counts" && m.counts_scale != 1)
    return {std::nullopt, "counts_scale " + Num(m.counts_scale) + ": must be 1 when the readings are counts"};
  if (m.sigma && (!std::isfinite(*m.sigma) || *m.sigma <= 0))
    return {std::nullopt, "sigma " + Num(*m.sigma) + ": expected a finite number > 0"};

  Calibration c;
  c.metadata = m;
  for (const ParameterSpec& spec : ParameterSpecs()) {
    const ParameterValue* found = nullptr;
    for (const ParameterValue& p : input.parameters) {
      if (p.name != spec.name) continue;
      if (found) return {std::nullopt, std::string("parameter ") + spec.name + " is given twice"};
      found = &p;
    }
    if (!found)
      return {std::nullopt, std::string("parameter ") + spec.name + " is missing (a calibration needs all 18)"};
    if (std::string why = CheckParameter(*found, spec); !why.empty()) return {std::nullopt, why};
    c.parameters.push_back(*found);
  }
  for (const ParameterValue& p : input.parameters)
    if (!FindParameterSpec(p.name))
      return {std::nullopt, "parameter '" + p.name + "' is not one of the estimator's targets"};

  BlockModel& b = c.block;
  for (const ParameterValue& p : c.parameters) {
    const ParameterSpec& spec = *FindParameterSpec(p.name);
    switch (spec.role) {
      case ParameterRole::kScaleFactor:
        (spec.positive_input ? b.scale_plus : b.scale_minus)(spec.row) = p.estimate;
        (spec.positive_input ? b.scale_plus_error : b.scale_minus_error)(spec.row) = p.guaranteed_error;
        break;
      case ParameterRole::kMisalignment:
        b.misalignment(spec.row, spec.column) = p.estimate;
        b.misalignment_error(spec.row, spec.column) = p.guaranteed_error;
        if (m.convention == "A2") {  // Γ symmetric: the same number above the diagonal
          b.misalignment(spec.column, spec.row) = p.estimate;
          b.misalignment_error(spec.column, spec.row) = p.guaranteed_error;
        }
        break;
      case ParameterRole::kBias:
        b.w(spec.row) = p.estimate;
        b.w_error(spec.row) = p.guaranteed_error;
        break;
      case ParameterRole::kMounting:
      case ParameterRole::kStand:
        break;
    }
  }
  c.bias = m.g_model * b.w;
  c.bias_error = m.g_model * b.w_error;
  for (SignPattern s = 0; s < kSignPatterns; ++s) {
    const Eigen::PartialPivLU<Eigen::Matrix3d> lu(b.Matrix(s));
    if (!(lu.rcond() > 1e-9))
      return {std::nullopt, "I + Γ for input signs " + SignPatternKey(s) + " is singular (reciprocal condition " +
                                Num(lu.rcond()) + "): the scale factors and misalignments are not a block's"};
    c.compensation[s] = lu.inverse();
  }
  out.calibration = std::move(c);
  return out;
}

}  // namespace standcal::calibration
