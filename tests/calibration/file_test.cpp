// calibration.yaml: writer and validating loader (docs/calibration.md §1).
#include <catch2/catch.hpp>

#include <regex>

#include "calibration_test_util.hpp"
#include "cli_test_util.hpp"
#include "standcal/calibration/calibration_file.hpp"
#include "standcal/estimator/model.hpp"

using namespace standcal::calibration;
using calibration_test::SampleInput;
using calibration_test::TempDir;

namespace {

Calibration Built(const CalibrationInput& in) {
  CalibrationResult r = BuildCalibration(in);
  INFO(r.error);
  REQUIRE(r.ok());
  return *r.calibration;
}

// The sample's text with one line replaced (the first line matching `from`).
std::string Edited(const std::string& text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.substr(0, at) + to + text.substr(at + from.size());
}

}  // namespace

TEST_CASE("the parameter list is the estimator's targets, names, units and order, in both conventions") {
  for (auto convention : {standcal::estimator::Convention::kA1, standcal::estimator::Convention::kA2}) {
    const auto targets = standcal::estimator::Targets(convention);
    REQUIRE(targets.size() == ParameterSpecs().size());
    for (std::size_t i = 0; i < targets.size(); ++i) {
      CHECK(targets[i].name == ParameterSpecs()[i].name);
      CHECK(targets[i].unit == ParameterSpecs()[i].unit);
    }
  }
}

TEST_CASE("calibration.yaml round trip: write then load gives the same calibration, number for number") {
  for (const std::string convention : {"A1", "A2"}) {
    const Calibration c = Built(SampleInput(convention));
    TempDir dir;
    const std::string path = dir / "calibration.yaml";
    REQUIRE(WriteCalibrationFile(c, path).empty());
    const CalibrationResult back = LoadCalibrationFile(path);
    INFO(back.error);
    REQUIRE(back.ok());
    const Calibration& d = *back.calibration;
    const CalibrationMetadata &m = c.metadata, &n = d.metadata;
    CHECK(n.block_serial == m.block_serial);
    CHECK(n.stand == m.stand);
    CHECK(n.run_id == m.run_id);
    CHECK(n.run_started_utc == m.run_started_utc);
    CHECK(n.run_finished_utc == m.run_finished_utc);
    CHECK(n.written_utc == m.written_utc);
    CHECK(n.software_version == m.software_version);
    CHECK(n.config_hash == m.config_hash);
    CHECK(n.convention == convention);
    CHECK(n.sigma == m.sigma);
    CHECK(n.g_model == m.g_model);
    CHECK(n.g_model_source == m.g_model_source);
    CHECK(n.reading_unit == m.reading_unit);
    CHECK(n.counts_scale == m.counts_scale);
    REQUIRE(d.parameters.size() == 18);
    int with_interval = 0;
    for (std::size_t i = 0; i < 18; ++i) {
      const ParameterValue &p = c.parameters[i], &q = d.parameters[i];
      CHECK(q.name == p.name);
      CHECK(q.unit == p.unit);
      CHECK(q.estimate == p.estimate);  // exact: 17 significant digits
      CHECK(q.guaranteed_error == p.guaranteed_error);
      REQUIRE(q.a_posteriori.has_value() == p.a_posteriori.has_value());
      if (p.a_posteriori) {
        ++with_interval;
        CHECK(q.a_posteriori->estimate == p.a_posteriori->estimate);
        CHECK(q.a_posteriori->half_width == p.a_posteriori->half_width);
      }
    }
    CHECK(with_interval == 6);
    CHECK(d.bias == c.bias);
    for (SignPattern s = 0; s < kSignPatterns; ++s) CHECK(d.compensation[s] == c.compensation[s]);
    // The file's compensation is what the formula in its header says.
    const std::string text = cli_test::ReadAll(path);
    CHECK(text.rfind("# standcal calibration of accelerometer block BLK-0042", 0) == 0);
    CHECK(text.find("#     f = C[s] * (r - b)") != std::string::npos);
    CHECK(text.find("schema: standcal-calibration/1") != std::string::npos);
    CHECK(text.find("not_determined:") != std::string::npos);
    CHECK(text.find("Δβ") != std::string::npos);
  }
}

TEST_CASE("metadata strings that look like other YAML survive the round trip") {
  CalibrationInput in = SampleInput();
  in.metadata.block_serial = "007";
  in.metadata.stand = "";
  in.metadata.software_version = "yes";
  in.metadata.config_hash = "null";
  in.metadata.run_id = "- [a]: #b";
  in.metadata.block_serial = "007\nschema: x";  // also in the header comment
  const CalibrationResult back = ParseCalibration(CalibrationYaml(Built(in)), "cal.yaml");
  INFO(back.error);
  REQUIRE(back.ok());
  CHECK(back.calibration->metadata.block_serial == "007\nschema: x");
  CHECK(back.calibration->metadata.stand == "");
  CHECK(back.calibration->metadata.software_version == "yes");
  CHECK(back.calibration->metadata.config_hash == "null");
  CHECK(back.calibration->metadata.run_id == "- [a]: #b");
}

TEST_CASE("the compensation matrices are (I + Γ_s)⁻¹ with Γ lower-triangular (A1) or symmetric (A2)") {
  for (const std::string convention : {"A1", "A2"}) {
    const Calibration c = Built(SampleInput(convention));
    const double g21 = c.Find("Gamma21")->estimate, g31 = c.Find("Gamma31")->estimate,
                 g32 = c.Find("Gamma32")->estimate;
    for (SignPattern s = 0; s < kSignPatterns; ++s) {
      Eigen::Matrix3d M = Eigen::Matrix3d::Identity();
      const char* axes[3][2] = {{"U11_plus", "U11_minus"}, {"U22_plus", "U22_minus"}, {"U33_plus", "U33_minus"}};
      for (int p = 0; p < 3; ++p) M(p, p) += c.Find(axes[p][(s >> p) & 1])->estimate;
      M(1, 0) = g21;
      M(2, 0) = g31;
      M(2, 1) = g32;
      if (convention == "A2") {
        M(0, 1) = g21;
        M(0, 2) = g31;
        M(1, 2) = g32;
      }
      CHECK((c.compensation[s] * M - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-15);
    }
    CHECK(c.bias.isApprox(9.81 *
                          Eigen::Vector3d(c.Find("w1")->estimate, c.Find("w2")->estimate, c.Find("w3")->estimate)));
  }
}

TEST_CASE("a file of another schema version is refused, naming the file, the key and what is allowed") {
  const std::string text = CalibrationYaml(Built(SampleInput()));
  const CalibrationResult newer =
      ParseCalibration(Edited(text, "schema: standcal-calibration/1", "schema: standcal-calibration/2"), "cal.yaml");
  REQUIRE_FALSE(newer.ok());
  CHECK(newer.error.find("cal.yaml") != std::string::npos);
  CHECK(newer.error.find("key 'schema'") != std::string::npos);
  CHECK(newer.error.find("standcal-calibration/2") != std::string::npos);
  CHECK(newer.error.find("does not read") != std::string::npos);
  CHECK(newer.error.find("allowed: standcal-calibration/1") != std::string::npos);

  const CalibrationResult foreign =
      ParseCalibration(Edited(text, "schema: standcal-calibration/1", "schema: imucal/3"), "x.yaml");
  REQUIRE_FALSE(foreign.ok());
  CHECK(foreign.error.find("not a standcal calibration schema") != std::string::npos);

  const CalibrationResult none = ParseCalibration("block_serial: A\n", "plain.yaml");
  REQUIRE_FALSE(none.ok());
  CHECK(none.error.find("plain.yaml: key 'schema': required") != std::string::npos);
}

TEST_CASE("loader errors name the key path and what is allowed") {
  const std::string text = CalibrationYaml(Built(SampleInput()));
  const std::string u11 = text.substr(text.find("    U11_plus: {"),
                                      text.find('\n', text.find("    U11_plus: {")) - text.find("    U11_plus: {"));
  struct Case {
    std::string from, to, key, allowed;
  };
  const Case cases[] = {
      {u11, std::regex_replace(u11, std::regex("guaranteed_error: [^,}]+"), "guaranteed_error: -1e-5"),
       "key 'block.scale_factors.U11_plus.guaranteed_error'", ">= 0"},
      {u11, std::regex_replace(u11, std::regex("estimate: [^,}]+"), "estimate: lots"),
       "key 'block.scale_factors.U11_plus.estimate'", "expected a number"},
      {u11, std::regex_replace(u11, std::regex("unit: \"1\""), "unit: \"g\""),
       "key 'block.scale_factors.U11_plus.unit'", "expected one of 1"},
      {u11, "    U11_plusx: {unit: \"1\", estimate: 0, guaranteed_error: 0}", "key 'block.scale_factors.U11_plusx'",
       "unknown key; allowed here: U11_plus, U11_minus"},
      {"convention: A1", "convention: A3", "key 'convention'", "A1 | A2"},
      {"  counts_scale:", "  counts_skale:", "key 'readings.counts_skale'", "unknown key"},
      {"\"+-+\":", "\"+-*\":", "key 'compensation.C.+-*'", "unknown key"},
  };
  for (const Case& c : cases) {
    const CalibrationResult r = ParseCalibration(Edited(text, c.from, c.to), "cal.yaml");
    INFO(c.to);
    REQUIRE_FALSE(r.ok());
    INFO(r.error);
    CHECK(r.error.find("cal.yaml") == 0);
    CHECK(r.error.find(c.key) != std::string::npos);
    CHECK(r.error.find(c.allowed) != std::string::npos);
  }
  // A parameter removed: the key that is missing is named.
  const CalibrationResult missing = ParseCalibration(Edited(text, u11 + "\n", ""), "cal.yaml");
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error.find("key 'block.scale_factors.U11_plus': required") != std::string::npos);
}

TEST_CASE("a hand-edited compensation matrix or bias that no longer matches the parameters is refused") {
  const Calibration c = Built(SampleInput());
  const std::string text = CalibrationYaml(c);
  // Change one digit of C["+++"]'s first entry.
  const std::size_t at = text.find("\"+++\":");
  const std::size_t row = text.find("- [", at);
  std::string edited = text;
  const std::size_t digit = edited.find_first_of("123456789", row + 6);
  edited[digit] = edited[digit] == '9' ? '8' : static_cast<char>(edited[digit] + 1);
  const CalibrationResult r = ParseCalibration(edited, "cal.yaml");
  REQUIRE_FALSE(r.ok());
  CHECK(r.error.find("key 'compensation.C.+++'") != std::string::npos);
  CHECK(r.error.find("does not match (I + Γ_s)⁻¹") != std::string::npos);

  // A1's Γ has no upper triangle: a number there is refused, naming the key.
  const CalibrationResult upper =
      ParseCalibration(Edited(text, "  misalignment_matrix:\n    estimate:\n      - [0, 0, 0]",
                              "  misalignment_matrix:\n    estimate:\n      - [0, 0.001, 0]"),
                       "cal.yaml");
  REQUIRE_FALSE(upper.ok());
  CHECK(upper.error.find("key 'block.misalignment_matrix.estimate': does not match the lower-triangular Γ") !=
        std::string::npos);

  const std::size_t b = text.find("  b: [");
  std::string edited_b = text;
  edited_b.insert(b + 6, "1");
  const CalibrationResult rb = ParseCalibration(edited_b, "cal.yaml");
  REQUIRE_FALSE(rb.ok());
  CHECK(rb.error.find("key 'compensation.b'") != std::string::npos);
}

TEST_CASE("a calibration needs all 18 parameters with finite estimates and bounds") {
  CalibrationInput in = SampleInput();
  in.parameters.pop_back();
  CHECK(BuildCalibration(in).error == "parameter w3 is missing (a calibration needs all 18)");
  in = SampleInput();
  in.parameters[4].guaranteed_error = std::nan("");
  CHECK(BuildCalibration(in).error.find("parameter U11_minus: guaranteed_error nan") == 0);
  in = SampleInput();
  in.parameters.push_back(in.parameters[0]);
  CHECK(BuildCalibration(in).error == "parameter kappa is given twice");
  in = SampleInput();
  in.parameters[0].unit = "deg";
  CHECK(BuildCalibration(in).error == "parameter kappa: unit 'deg', expected 'rad'");
  in = SampleInput();
  in.metadata.reading_unit = "counts";
  CHECK(BuildCalibration(in).error.find("must be 1 when the readings are counts") != std::string::npos);
  in = SampleInput();
  in.parameters[3].estimate = -1;  // U11_plus = −1: the + matrices are singular
  CHECK(BuildCalibration(in).error.find("is singular") != std::string::npos);
}

TEST_CASE("a missing or unreadable file is an error naming it") {
  const CalibrationResult r = LoadCalibrationFile("/nonexistent/calibration.yaml");
  REQUIRE_FALSE(r.ok());
  CHECK(r.error == "/nonexistent/calibration.yaml: cannot open the file for reading");
  const CalibrationResult s = ParseCalibration("schema: [1, 2\n", "broken.yaml");
  REQUIRE_FALSE(s.ok());
  CHECK(s.error.find("broken.yaml: key '(syntax)'") == 0);
}
