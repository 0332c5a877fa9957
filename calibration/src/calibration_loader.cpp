// calibration.yaml, read and validated (docs/calibration.md §1). Every error
// names the file, the key path and what is allowed (config::Section).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "standcal/calibration/calibration_file.hpp"
#include "standcal/config/section.hpp"

namespace standcal::calibration {

namespace {

using config::ConfigError;
using config::Section;

// Matrices and b are recomputed from the parameters (17 significant digits
// each) and must agree with the file's to this, absolute: entries are ≈ 1 (C)
// or ≈ ĝ·w (b), so a few ulps of rounding pass and any edited digit fails.
constexpr double kMatrixTolerance = 1e-12;

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

ParameterValue ReadParameter(const Section& group, const ParameterSpec& spec) {
  if (!group.Has(spec.name))
    group.Fail(spec.name, std::string("required: the ") + ToString(spec.role) + " " + spec.name +
                              " as {unit, estimate, guaranteed_error[, a_posteriori]}");
  const Section s = group.Child(spec.name);
  s.RejectUnknownKeys({"unit", "estimate", "guaranteed_error", "a_posteriori"});
  ParameterValue p;
  p.name = spec.name;
  p.unit = s.Choice("unit", {spec.unit});
  p.estimate = s.Number("estimate");
  p.guaranteed_error = s.Number("guaranteed_error", std::nullopt, 0.0);
  if (s.Has("a_posteriori")) {
    const Section a = s.Child("a_posteriori");
    a.RejectUnknownKeys({"estimate", "half_width"});
    p.a_posteriori = Interval{a.Number("estimate"), a.Number("half_width", std::nullopt, 0.0)};
  }
  return p;
}

// Reads the parameters of the given roles from `group`, refusing other keys.
void ReadGroup(const Section& group, std::initializer_list<ParameterRole> roles, std::vector<ParameterValue>& into) {
  if (!group.IsDefined()) group.Fail("", "required: a mapping of parameters");
  std::vector<std::string> names;
  for (const ParameterSpec& spec : ParameterSpecs())
    for (ParameterRole r : roles)
      if (spec.role == r) names.push_back(spec.name);
  // RejectUnknownKeys takes an initializer_list; check by hand with the same wording.
  std::string allowed;
  for (const std::string& n : names) allowed += (allowed.empty() ? "" : ", ") + n;
  for (const auto& kv : group.node()) {
    if (!kv.first.IsScalar()) group.Fail("", "keys must be plain names; allowed here: " + allowed);
    bool known = false;
    for (const std::string& n : names) known = known || kv.first.Scalar() == n;
    if (!known) group.Fail(kv.first.Scalar(), "unknown key; allowed here: " + allowed);
  }
  for (const ParameterSpec& spec : ParameterSpecs())
    for (ParameterRole r : roles)
      if (spec.role == r) into.push_back(ReadParameter(group, spec));
}

Eigen::Matrix3d ReadMatrix(const Section& s, const std::string& key) {
  const auto rows = s.NumberRows(key, 3, 3);
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = rows[r][c];
  return m;
}

Eigen::Vector3d ReadVector(const Section& s, const std::string& key) {
  const auto v = s.Numbers(key, 3);
  return {v[0], v[1], v[2]};
}

void CheckAgrees(const Section& s, const std::string& key, double difference, const std::string& what) {
  if (!(difference <= kMatrixTolerance))
    s.Fail(key, "does not match " + what + " (largest difference " + Num(difference) + ", allowed " +
                    Num(kMatrixTolerance) +
                    "); these numbers are derived: edit the block's parameters and write the file again");
}

Calibration Parse(const Section& root) {
  // The schema first: a file of another version is refused before anything
  // else is read, since its keys may mean other things.
  if (!root.Has("schema"))
    root.Fail("schema",
              std::string("required: this is not a standcal calibration file (expected schema: ") + kSchema + ")");
  const std::string schema = root.String("schema");
  if (schema != kSchema) {
    const bool ours = schema.rfind("standcal-calibration/", 0) == 0;
    root.Fail("schema", "'" + schema + "' is " +
                            (ours ? "a version of the calibration schema this software does not read"
                                  : "not a standcal calibration schema") +
                            "; allowed: " + kSchema);
  }
  root.RejectUnknownKeys({"schema", "block_serial", "stand", "run_id", "run_started_utc", "run_finished_utc",
                          "written_utc", "software_version", "config_hash", "convention", "frame", "sigma", "g_model",
                          "readings", "block", "stand_and_mounting", "compensation", "not_determined"});
  CalibrationInput in;
  CalibrationMetadata& m = in.metadata;
  m.block_serial = root.String("block_serial");
  m.stand = root.String("stand");
  m.run_id = root.String("run_id");
  m.run_started_utc = root.String("run_started_utc");
  m.run_finished_utc = root.String("run_finished_utc");
  m.written_utc = root.String("written_utc");
  m.software_version = root.String("software_version");
  m.config_hash = root.String("config_hash");
  m.convention = root.Choice("convention", {"A1", "A2"});
  root.String("frame");  // descriptive; derived from the convention
  if (root.Has("sigma")) {
    m.sigma = root.Number("sigma", std::nullopt, 0.0);
    if (!(*m.sigma > 0)) root.Fail("sigma", "expected a number > 0, got 0");
  }
  const Section readings = root.Child("readings");
  if (!readings.IsDefined()) root.Fail("readings", "required: {unit: m/s2 | g | counts, counts_scale: number > 0}");
  readings.RejectUnknownKeys({"unit", "counts_scale"});
  m.reading_unit = readings.Choice("unit", {"m/s2", "g", "counts"});
  m.counts_scale = readings.Number("counts_scale");
  if (!(m.counts_scale > 0)) readings.Fail("counts_scale", "expected a number > 0, got " + Num(m.counts_scale));
  if (m.reading_unit == "counts" && m.counts_scale != 1)
    readings.Fail("counts_scale", "must be 1 when readings.unit is counts, got " + Num(m.counts_scale));
  const Section g = root.Child("g_model");
  if (!g.IsDefined()) root.Fail("g_model", "required: {value: number > 0, unit, source}");
  g.RejectUnknownKeys({"value", "unit", "source"});
  m.g_model = g.Number("value");
  if (!(m.g_model > 0)) g.Fail("value", "expected a number > 0, got " + Num(m.g_model));
  g.Choice("unit", {m.reading_unit});
  m.g_model_source = g.String("source");

  const Section block = root.Child("block");
  if (!block.IsDefined()) root.Fail("block", "required: {scale_factors, misalignment, bias}");
  block.RejectUnknownKeys({"scale_factors", "misalignment", "bias", "misalignment_matrix"});
  ReadGroup(block.Child("scale_factors"), {ParameterRole::kScaleFactor}, in.parameters);
  ReadGroup(block.Child("misalignment"), {ParameterRole::kMisalignment}, in.parameters);
  ReadGroup(block.Child("bias"), {ParameterRole::kBias}, in.parameters);
  ReadGroup(root.Child("stand_and_mounting"), {ParameterRole::kStand, ParameterRole::kMounting}, in.parameters);

  const YAML::Node nd = root.node()["not_determined"];
  if (!nd.IsDefined() || !nd.IsSequence() || nd.size() == 0)
    root.Fail("not_determined", "required: a list of sentences saying what the calibration does not determine");
  for (std::size_t i = 0; i < nd.size(); ++i)
    if (!nd[i].IsScalar())
      root.Fail("not_determined", "element " + std::to_string(i + 1) + " is not a sentence (a string)");

  CalibrationResult built = BuildCalibration(in);
  if (!built.ok()) root.Fail("block", built.error);
  Calibration c = std::move(*built.calibration);

  const Section mm = block.Child("misalignment_matrix");
  if (!mm.IsDefined())
    block.Fail("misalignment_matrix", "required: {estimate, guaranteed_error} (3 rows of 3 numbers each)");
  mm.RejectUnknownKeys({"estimate", "guaranteed_error"});
  const std::string layout = c.metadata.convention == "A2" ? "symmetric" : "lower-triangular";
  CheckAgrees(mm, "estimate", (ReadMatrix(mm, "estimate") - c.block.misalignment).cwiseAbs().maxCoeff(),
              "the " + layout + " Γ of block.misalignment (" + c.metadata.convention + ", zero diagonal)");
  CheckAgrees(mm, "guaranteed_error",
              (ReadMatrix(mm, "guaranteed_error") - c.block.misalignment_error).cwiseAbs().maxCoeff(),
              "the guaranteed errors of block.misalignment, placed as in estimate");

  const Section comp = root.Child("compensation");
  if (!comp.IsDefined()) root.Fail("compensation", "required: {b, b_guaranteed_error, C}");
  comp.RejectUnknownKeys({"b", "b_guaranteed_error", "C"});
  CheckAgrees(comp, "b", (ReadVector(comp, "b") - c.bias).cwiseAbs().maxCoeff(), "g_model.value × block.bias (w1..w3)");
  CheckAgrees(comp, "b_guaranteed_error", (ReadVector(comp, "b_guaranteed_error") - c.bias_error).cwiseAbs().maxCoeff(),
              "g_model.value × the biases' guaranteed errors");
  const Section matrices = comp.Child("C");
  if (!matrices.IsDefined()) comp.Fail("C", "required: the eight matrices \"+++\" … \"---\"");
  matrices.RejectUnknownKeys({"+++", "-++", "+-+", "++-", "--+", "-+-", "+--", "---"});
  for (SignPattern s = 0; s < kSignPatterns; ++s) {
    const std::string key = SignPatternKey(s);
    if (!matrices.Has(key)) matrices.Fail(key, "required: C for input signs " + key + " (3 rows of 3 numbers)");
    CheckAgrees(matrices, key, (ReadMatrix(matrices, key) - c.compensation[s]).cwiseAbs().maxCoeff(),
                "(I + Γ_s)⁻¹ from block.scale_factors and block.misalignment");
  }
  return c;
}

}  // namespace

CalibrationResult ParseCalibration(const std::string& text, const std::string& file) {
  try {
    return {Parse(Section::LoadString(text, file)), ""};
  } catch (const ConfigError& e) {
    return {std::nullopt, e.what()};
  } catch (const YAML::Exception& e) {  // defensive: Section should have turned these into ConfigError
    return {std::nullopt, file + ": " + e.what()};
  }
}

CalibrationResult LoadCalibrationFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {std::nullopt, path + ": cannot open the file for reading"};
  std::stringstream text;
  text << in.rdbuf();
  return ParseCalibration(text.str(), path);
}

}  // namespace standcal::calibration
