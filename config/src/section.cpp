#include "standcal/config/section.hpp"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace standcal::config {

namespace {
std::string Describe(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list of " + std::to_string(n.size());
  return "a mapping";
}
std::string FormatNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
std::string Range(std::optional<double> min, std::optional<double> max) {
  if (min && max) return " in [" + FormatNumber(*min) + ", " + FormatNumber(*max) + "]";
  if (min) return " >= " + FormatNumber(*min);
  if (max) return " <= " + FormatNumber(*max);
  return "";
}
}  // namespace

ConfigError::ConfigError(std::string file, std::string key, std::string what_is_allowed)
    : std::runtime_error(file + ": key '" + key + "': " + what_is_allowed),
      file_(std::move(file)),
      key_(std::move(key)) {}

Section::Section(std::string file, std::string path, YAML::Node node)
    : file_(std::move(file)), path_(std::move(path)), node_(std::move(node)) {}

Section Section::LoadFile(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw ConfigError(file, "(file)", "cannot open the file for reading");
  std::stringstream text;
  text << in.rdbuf();
  return LoadString(text.str(), file);
}

Section Section::LoadString(const std::string& text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(file, "(syntax)", "not valid YAML at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (root.IsDefined() && !root.IsNull() && !root.IsMap())
    throw ConfigError(file, "(top level)", "expected a mapping of keys, got " + Describe(root));
  return Section(file, "", root);
}

std::string Section::KeyPath(const std::string& key) const {
  if (key.empty()) return path_.empty() ? "(top level)" : path_;
  return path_.empty() ? key : path_ + "." + key;
}

void Section::Fail(const std::string& key, const std::string& what_is_allowed) const {
  throw ConfigError(file_, KeyPath(key), what_is_allowed);
}

YAML::Node Section::Get(const std::string& key) const {
  if (!IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
  return node_[key];
}

bool Section::Has(const std::string& key) const {
  if (!IsDefined()) return false;
  YAML::Node n = node_[key];
  return n.IsDefined() && !n.IsNull();
}

Section Section::Child(const std::string& key) const {
  YAML::Node n = Get(key);
  if (n.IsDefined() && !n.IsNull() && !n.IsMap())
    Fail(key, "expected a mapping (key: value lines), got " + Describe(n));
  return Section(file_, KeyPath(key), n);
}

void Section::RejectUnknownKeys(std::initializer_list<const char*> allowed) const {
  if (!IsDefined() || !node_.IsMap()) return;
  std::set<std::string> ok(allowed.begin(), allowed.end());
  auto list = [&] {
    std::string l;
    for (const auto& a : allowed) l += (l.empty() ? "" : ", ") + std::string(a);
    return l;
  };
  for (const auto& kv : node_) {
    // A list or mapping used as a key (`[a, b]: 1`, `? {x: 1}`) has no name:
    // as<std::string>() would throw a yaml-cpp exception, not a ConfigError.
    if (kv.first.IsSequence() || kv.first.IsMap())
      Fail("", "a key here is " + Describe(kv.first) + "; keys must be plain names, allowed here: " + list());
    const std::string k = kv.first.as<std::string>();
    if (!ok.count(k)) Fail(k, "unknown key; allowed here: " + list());
  }
}

double Section::Number(const std::string& key, std::optional<double> default_value, std::optional<double> min,
                       std::optional<double> max) const {
  YAML::Node n = Get(key);
  double v;
  if (!n.IsDefined() || n.IsNull()) {
    if (!default_value) Fail(key, "required: a number" + Range(min, max));
    v = *default_value;
  } else {
    // convert<>::decode is what as<>() calls, without as<>()'s exception.
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v))
      Fail(key, "expected a number" + Range(min, max) + ", got " + Describe(n));
    if (!std::isfinite(v)) Fail(key, "expected a finite number, got " + Describe(n));
  }
  if ((min && v < *min) || (max && v > *max))
    Fail(key, "expected a number" + Range(min, max) + ", got " + FormatNumber(v));
  return v;
}

long Section::Integer(const std::string& key, std::optional<long> default_value, std::optional<long> min,
                      std::optional<long> max) const {
  YAML::Node n = Get(key);
  auto range =
      Range(min ? std::optional<double>(*min) : std::nullopt, max ? std::optional<double>(*max) : std::nullopt);
  long v;
  if (!n.IsDefined() || n.IsNull()) {
    if (!default_value) Fail(key, "required: an integer" + range);
    v = *default_value;
  } else {
    if (!n.IsScalar() || !YAML::convert<long>::decode(n, v))
      Fail(key, "expected an integer" + range + ", got " + Describe(n));
  }
  if ((min && v < *min) || (max && v > *max)) Fail(key, "expected an integer" + range + ", got " + std::to_string(v));
  return v;
}

bool Section::Boolean(const std::string& key, std::optional<bool> default_value) const {
  YAML::Node n = Get(key);
  if (!n.IsDefined() || n.IsNull()) {
    if (!default_value) Fail(key, "required: true or false");
    return *default_value;
  }
  bool v = false;
  if (n.IsScalar() && YAML::convert<bool>::decode(n, v)) return v;
  Fail(key, "expected true or false, got " + Describe(n));
}

std::string Section::String(const std::string& key, std::optional<std::string> default_value) const {
  YAML::Node n = Get(key);
  if (!n.IsDefined() || n.IsNull()) {
    if (!default_value) Fail(key, "required: a string");
    return *default_value;
  }
  if (!n.IsScalar()) Fail(key, "expected a string, got " + Describe(n));
  return n.Scalar();
}

std::string Section::Choice(const std::string& key, const std::vector<std::string>& allowed,
                            std::optional<std::string> default_value) const {
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : " | ") + a;
  YAML::Node n = Get(key);
  if (!n.IsDefined() || n.IsNull()) {
    if (!default_value) Fail(key, "required: one of " + list);
    return *default_value;
  }
  if (n.IsScalar())
    for (const auto& a : allowed)
      if (n.Scalar() == a) return a;
  Fail(key, "expected one of " + list + ", got " + Describe(n));
}

std::vector<double> Section::Numbers(const std::string& key, std::size_t size,
                                     std::optional<std::vector<double>> default_value) const {
  YAML::Node n = Get(key);
  const std::string want = size ? "a list of " + std::to_string(size) + " numbers" : "a list of numbers";
  if (!n.IsDefined() || n.IsNull()) {
    if (!default_value) Fail(key, "required: " + want);
    return *default_value;
  }
  if (!n.IsSequence() || (size && n.size() != size)) Fail(key, "expected " + want + ", got " + Describe(n));
  std::vector<double> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    double v = 0;
    if (!n[i].IsScalar() || !YAML::convert<double>::decode(n[i], v))
      Fail(key, "expected " + want + "; element " + std::to_string(i + 1) + " is " + Describe(n[i]));
    if (!std::isfinite(v)) Fail(key, "element " + std::to_string(i + 1) + " is not finite");
    out.push_back(v);
  }
  return out;
}

std::vector<std::vector<double>> Section::NumberRows(const std::string& key, std::size_t rows, std::size_t cols) const {
  YAML::Node n = Get(key);
  const std::string want = std::to_string(rows) + " rows of " + std::to_string(cols) + " numbers";
  if (!n.IsSequence() || n.size() != rows) Fail(key, "expected " + want + ", got " + Describe(n));
  std::vector<std::vector<double>> out;
  for (std::size_t r = 0; r < rows; ++r) {
    const YAML::Node row = n[r];
    bool ok = row.IsSequence() && row.size() == cols;
    std::vector<double> values;
    for (std::size_t c = 0; ok && c < cols; ++c) {
      double v = 0;
      ok = row[c].IsScalar() && YAML::convert<double>::decode(row[c], v) && std::isfinite(v);
      values.push_back(v);
    }
    if (!ok) Fail(key, "expected " + want + "; row " + std::to_string(r + 1) + " is " + Describe(row));
    out.push_back(std::move(values));
  }
  return out;
}

}  // namespace standcal::config
