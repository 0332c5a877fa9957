#pragma once
// Typed, checked access to a YAML configuration section.
//
// Every accessor that fails throws ConfigError whose message names the file,
// the full key path (e.g. `grid.alpha`) and what is allowed. Exceptions are
// used only here, while configuration is parsed at start-up; the control loop
// never sees them.
#include <yaml-cpp/yaml.h>

#include <initializer_list>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace standcal::config {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, std::string key, std::string what_is_allowed);
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  std::string key_;
};

class Section {
 public:
  Section(std::string file, std::string path, YAML::Node node);

  // Loads a file; throws ConfigError if it is missing or not valid YAML.
  static Section LoadFile(const std::string& file);
  // Parses YAML text; `file` is the name used in messages.
  static Section LoadString(const std::string& text, const std::string& file = "<string>");

  bool Has(const std::string& key) const;
  // A sub-mapping. Missing key gives an empty section (all defaults apply).
  Section Child(const std::string& key) const;
  // Mapping keys not in `allowed` are errors (typos must not be silently ignored).
  void RejectUnknownKeys(std::initializer_list<const char*> allowed) const;

  double Number(const std::string& key, std::optional<double> default_value = std::nullopt,
                std::optional<double> min = std::nullopt, std::optional<double> max = std::nullopt) const;
  long Integer(const std::string& key, std::optional<long> default_value = std::nullopt,
               std::optional<long> min = std::nullopt, std::optional<long> max = std::nullopt) const;
  bool Boolean(const std::string& key, std::optional<bool> default_value = std::nullopt) const;
  std::string String(const std::string& key, std::optional<std::string> default_value = std::nullopt) const;
  std::string Choice(const std::string& key, const std::vector<std::string>& allowed,
                     std::optional<std::string> default_value = std::nullopt) const;
  // A list of exactly `size` numbers (size 0 = any length).
  std::vector<double> Numbers(const std::string& key, std::size_t size,
                              std::optional<std::vector<double>> default_value = std::nullopt) const;

  // A matrix given as `rows` lists of `cols` numbers each.
  std::vector<std::vector<double>> NumberRows(const std::string& key, std::size_t rows, std::size_t cols) const;

  // Errors at this section's key or one of its children.
  [[noreturn]] void Fail(const std::string& key, const std::string& what_is_allowed) const;

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  std::string KeyPath(const std::string& key) const;
  const YAML::Node& node() const { return node_; }
  bool IsDefined() const { return node_.IsDefined() && !node_.IsNull(); }

 private:
  YAML::Node Get(const std::string& key) const;
  std::string file_;
  std::string path_;
  YAML::Node node_;
};

}  // namespace standcal::config
