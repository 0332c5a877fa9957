#pragma once
// Command and reply templates of command-set descriptions (docs/protocols.md
// §5): literal bytes with values in braces, `{name}` or `{name:converter}`,
// e.g. "@{address}POS A{alpha},B{beta}" or "{alpha:deg},{beta:deg}". A
// template writes a command (Format) and reads a reply (Match); the
// simulator uses the same template the other way round. "{{" and "}}" are
// literal braces. {status.NAME} names one of several status words. Pure.
#include <array>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "standcal/common/result.hpp"
#include "standcal/drivers/value_converter.hpp"

namespace standcal::drivers {

// The values a template may carry. `ignore` reads a value and drops it.
enum class TemplateValue { kAddress, kAlpha, kBeta, kStatus, kFaultCode, kCode, kText, kIgnore };
inline constexpr size_t kTemplateValues = 8;
const char* ToString(TemplateValue v);  // "address", "alpha", ...

struct TemplateValues {
  std::array<double, kTemplateValues> number{};
  std::array<bool, kTemplateValues> has{};
  std::string text;
  // Status words by name: {status} is "status", {status.NAME} is NAME (a
  // per-axis exchange's words are alpha.NAME and beta.NAME).
  std::map<std::string, double> words;
  void Set(TemplateValue v, double x) {
    number[static_cast<size_t>(v)] = x;
    has[static_cast<size_t>(v)] = true;
  }
  bool Has(TemplateValue v) const { return has[static_cast<size_t>(v)]; }
  double Get(TemplateValue v) const { return number[static_cast<size_t>(v)]; }
};

class CommandTemplate {
 public:
  CommandTemplate() = default;
  // Converters by name; a value without ":converter" uses the converter named
  // after it ("alpha" and "beta" use "angle"), then the built-ins "integer"
  // (address, fault_code, code) and "text" (text). Returns false with *error.
  static bool Compile(const std::string& text, const std::map<std::string, ValueConverter>& converters,
                      CommandTemplate& out, std::string* error);

  // The bytes to send; kInvalidArgument if a value is missing or does not fit.
  Result<std::string> Format(const TemplateValues& values) const;
  // Whether `line` is this template; fills `out` with the values read. On a
  // mismatch *why says where and what was expected.
  bool Match(std::string_view line, TemplateValues& out, std::string* why) const;
  bool Uses(TemplateValue v) const;
  // The status words read (or written) here, with their converters.
  std::vector<std::pair<std::string, const ValueConverter*>> Words() const;
  // The converter of the first use of `v` (nullptr if unused).
  const ValueConverter* ConverterOf(TemplateValue v) const;
  const std::string& text() const { return text_; }
  bool empty() const { return parts_.empty(); }

 private:
  struct Part {
    bool is_value = false;
    std::string literal;
    TemplateValue value = TemplateValue::kIgnore;
    std::string word;  // kStatus: the word's name
    ValueConverter converter;
  };
  std::string text_;
  std::vector<Part> parts_;
};

// Bytes for people: printable ASCII as is, the rest as <CR>, <LF>, <ACK>,
// <NAK>, <ETX>, ... or <0xNN>; at most `max` bytes, then "...".
std::string ShowBytes(std::string_view bytes, size_t max = 120);

}  // namespace standcal::drivers
