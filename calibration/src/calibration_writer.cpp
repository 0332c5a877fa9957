// calibration.yaml, written (docs/calibration.md §1 is the schema).
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <ctime>

#include "standcal/calibration/calibration_file.hpp"
#include "standcal/common/atomic_file.hpp"

namespace standcal::calibration {

namespace {

std::string UtcNow() {
  const std::time_t secs = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// Text for a comment line: line breaks and other control characters would end
// the comment and turn the rest into YAML.
std::string OneLine(const std::string& s) {
  std::string out = s;
  for (char& ch : out)
    if (static_cast<unsigned char>(ch) < 0x20) ch = ' ';
  return out;
}

// The header comment: how to use the file without reading any documentation.
std::string Header(const Calibration& c) {
  const CalibrationMetadata& m = c.metadata;
  const std::string unit = m.reading_unit;
  std::string h;
  h += "# standcal calibration of accelerometer block " + OneLine(m.block_serial) + " (run " + OneLine(m.run_id) +
       ", stand " + OneLine(m.stand) + ")\n";
  h += "#\n";
  h += "# To apply it: for raw readings r = (r1, r2, r3) of this block in " + unit + "\n";
  h += "# (raw counts: r = counts * readings.counts_scale), the specific force in the\n";
  h += "# block's own frame is\n";
  h += "#\n";
  h += "#     f = C[s] * (r - b)\n";
  h += "#\n";
  h += "# with b = compensation.b and s = the signs of (r - b), one character per axis,\n";
  h += "# '+' for >= 0 and '-' for < 0 (e.g. \"+-+\"): C[\"+++\"] is C+, C[\"---\"] is C-,\n";
  h += "# the other six mix the axes' signs. f is in " + unit + ", scaled so that gravity\n";
  h += "# reads g_model.value (see not_determined); its frame is described by `frame`.\n";
  h += "#\n";
  h += "# C[s] = (I + G_s)^-1: G_s has the scale factors U_pp of block.scale_factors on\n";
  h += "# its diagonal (U_pp_plus or U_pp_minus by the sign of axis p) and the\n";
  h += "# misalignments Gamma_pj of block.misalignment off it\n# (" +
       std::string(m.convention == "A2" ? "A2: symmetric, Gamma_jp = Gamma_pj"
                                        : "A1: lower triangle, Gamma_12 = Gamma_13 = Gamma_23 = 0") +
       "). The block's model is r = (I + G_s) f + b,\n# with b = g_model.value * (w1, w2, w3).\n";
  h += "# Every estimate has its guaranteed (worst-case) error; with them |f - f_true|\n";
  h += "# is bounded per axis as docs/calibration.md section 3 derives (standcal apply\n";
  h += "# prints it). stand_and_mounting is recorded here but is not part of the block.\n";
  h += "# Schema: docs/calibration.md.\n";
  return h;
}

void EmitParameter(YAML::Emitter& e, const ParameterValue& p) {
  e << YAML::Key << p.name << YAML::Value << YAML::Flow << YAML::BeginMap;
  e << YAML::Key << "unit" << YAML::Value << YAML::DoubleQuoted << p.unit;
  e << YAML::Key << "estimate" << YAML::Value << p.estimate;
  e << YAML::Key << "guaranteed_error" << YAML::Value << p.guaranteed_error;
  if (p.a_posteriori) {
    e << YAML::Key << "a_posteriori" << YAML::Value << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "estimate" << YAML::Value << p.a_posteriori->estimate;
    e << YAML::Key << "half_width" << YAML::Value << p.a_posteriori->half_width;
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
}

void EmitGroup(YAML::Emitter& e, const Calibration& c, const char* key, std::initializer_list<ParameterRole> roles) {
  e << YAML::Key << key << YAML::Value << YAML::BeginMap;
  for (const ParameterValue& p : c.parameters) {
    const ParameterRole role = FindParameterSpec(p.name)->role;
    for (ParameterRole r : roles)
      if (r == role) EmitParameter(e, p);
  }
  e << YAML::EndMap;
}

void EmitVector(YAML::Emitter& e, const Eigen::Vector3d& v) {
  e << YAML::Flow << YAML::BeginSeq << v(0) << v(1) << v(2) << YAML::EndSeq;
}

void EmitMatrix(YAML::Emitter& e, const Eigen::Matrix3d& m) {
  e << YAML::BeginSeq;
  for (int r = 0; r < 3; ++r) EmitVector(e, m.row(r).transpose());
  e << YAML::EndSeq;
}

}  // namespace

std::string CalibrationYaml(const Calibration& c) {
  const CalibrationMetadata& m = c.metadata;
  YAML::Emitter e;
  e.SetDoublePrecision(17);  // round-trip exact
  e << YAML::BeginMap;
  e << YAML::Key << "schema" << YAML::Value << kSchema;
  e << YAML::Key << "block_serial" << YAML::Value << m.block_serial;
  e << YAML::Key << "stand" << YAML::Value << m.stand;
  e << YAML::Key << "run_id" << YAML::Value << m.run_id;
  e << YAML::Key << "run_started_utc" << YAML::Value << m.run_started_utc;
  e << YAML::Key << "run_finished_utc" << YAML::Value << m.run_finished_utc;
  e << YAML::Key << "written_utc" << YAML::Value << (m.written_utc.empty() ? UtcNow() : m.written_utc);
  e << YAML::Key << "software_version" << YAML::Value << m.software_version;
  e << YAML::Key << "config_hash" << YAML::Value << m.config_hash;
  e << YAML::Key << "convention" << YAML::Value << m.convention;
  e << YAML::Key << "frame" << YAML::Value << c.FrameDescription();
  if (m.sigma) e << YAML::Key << "sigma" << YAML::Value << *m.sigma;
  e << YAML::Key << "g_model" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "value" << YAML::Value << m.g_model;
  e << YAML::Key << "unit" << YAML::Value << m.reading_unit;
  e << YAML::Key << "source" << YAML::Value << m.g_model_source;
  e << YAML::EndMap;
  e << YAML::Key << "readings" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "unit" << YAML::Value << m.reading_unit;
  e << YAML::Key << "counts_scale" << YAML::Value << m.counts_scale;
  e << YAML::EndMap;

  e << YAML::Key << "block" << YAML::Value << YAML::BeginMap;
  EmitGroup(e, c, "scale_factors", {ParameterRole::kScaleFactor});
  EmitGroup(e, c, "misalignment", {ParameterRole::kMisalignment});
  EmitGroup(e, c, "bias", {ParameterRole::kBias});
  // The misalignments as the matrix Γ off the diagonal (zero diagonal), for
  // reading; derived from block.misalignment by the convention.
  e << YAML::Key << "misalignment_matrix" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "estimate" << YAML::Value;
  EmitMatrix(e, c.block.misalignment);
  e << YAML::Key << "guaranteed_error" << YAML::Value;
  EmitMatrix(e, c.block.misalignment_error);
  e << YAML::EndMap;
  e << YAML::EndMap;
  EmitGroup(e, c, "stand_and_mounting", {ParameterRole::kStand, ParameterRole::kMounting});

  e << YAML::Key << "compensation" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "b" << YAML::Value;
  EmitVector(e, c.bias);
  e << YAML::Key << "b_guaranteed_error" << YAML::Value;
  EmitVector(e, c.bias_error);
  e << YAML::Key << "C" << YAML::Value << YAML::BeginMap;
  // +++ first, then one axis negative, …, --- last.
  for (SignPattern s : {0, 1, 2, 4, 3, 5, 6, 7}) {
    e << YAML::Key << YAML::DoubleQuoted << SignPatternKey(s) << YAML::Value;
    EmitMatrix(e, c.compensation[s]);
  }
  e << YAML::EndMap;
  e << YAML::EndMap;

  e << YAML::Key << "not_determined" << YAML::Value << YAML::BeginSeq;
  for (const std::string& s : c.NotDetermined()) e << s;
  e << YAML::EndSeq;
  e << YAML::EndMap;
  return Header(c) + e.c_str() + "\n";
}

std::string WriteCalibrationFile(const Calibration& c, const std::string& path) {
  const Status s = WriteFileAtomically(path, CalibrationYaml(c));
  return s.ok() ? std::string() : s.error().message;
}

}  // namespace standcal::calibration
