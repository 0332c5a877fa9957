#pragma once
// Format converters of command-set descriptions (docs/protocols.md §5): how
// one value (an angle, a status word, a code) is written into a command and
// read out of a reply, in the spirit of StreamDevice's %f / %d / %x. Pure.
//
//   decimal       "12.5000"     value * scale, `decimals` after the point
//   nr3           "+1.23456789E+02"  SCPI / IEEE 488.2 NR3: a mantissa with `decimals` digits, an exponent
//   fixed         "125000"      value * 10^decimals as an integer
//   integer       "-120"        round(value * scale), decimal digits
//   hex           "528F"        round(value * scale) as hex, two's complement when signed
//   binary_angle  "528F"        scaled-binary angle: degrees = word * 360 / 2^bits (hex or decimal word)
//   tokens        "ENA,MOV"     status flags as named tokens (the value is a StatusBits word)
//   text          anything up to the next literal character (error texts)
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "standcal/common/result.hpp"

namespace standcal::config {
class Section;
}

namespace standcal::drivers {

struct ValueConverter {
  enum class Kind { kDecimal, kFixed, kInteger, kHex, kBinaryAngle, kTokens, kText, kNr3 };
  Kind kind = Kind::kInteger;
  std::string name;  // its key under `converters:` (or a built-in name)
  int decimals = 4;  // decimal: written digits after the point; fixed: implied decimals; nr3: mantissa digits
  int digits = 0;    // integer / fixed / hex / binary_angle: written width (zero-padded); hex: read exactly
  bool is_signed = false;
  double scale = 1;        // wire units per value unit (counts per degree)
  int bits = 32;           // binary_angle: word width; hex / integer without digits: range
  bool hex_word = true;    // binary_angle: the word in hex (else decimal)
  bool upper = true;       // hex letters when writing
  bool plus_sign = false;  // decimal / integer: "+1.5" when writing
  // tokens: flag name (enabled, moving, in_position, fault, estop, limit, homed) -> token
  std::map<std::string, std::string> tokens;
  std::map<std::string, std::string> more_tokens;  // further token -> flag (a flag with a list of tokens)
  std::string separator = ",";
  std::vector<std::string> ignore;  // tokens that carry no flag
  std::string none;                 // written when no flag is set (e.g. IDLE); read as no flag
  bool unknown_tokens_ok = false;

  // The value as the device writes it; kInvalidArgument if it does not fit.
  Result<std::string> Format(double value) const;
  // Reads one value at the start of `in`. `stop` is the first character of
  // the literal that follows in the template (0 if none): tokens and text end
  // there. Returns the characters consumed (tokens and text may take none),
  // -1 if `in` does not start with a value of this kind (then *why says what
  // was expected).
  long Scan(std::string_view in, char stop, double* value, std::string* text, std::string* why) const;

  // Smallest step of a value (degrees for an angle converter); 0 for text / tokens.
  double Resolution() const;
  // Binary angles wrap: every angle has a word (modulo 360).
  bool Wraps() const { return kind == Kind::kBinaryAngle; }
  // "" if every value in [lo, hi] can be written, else why not.
  std::string RangeProblem(double lo, double hi) const;
  bool Numeric() const { return kind != Kind::kText && kind != Kind::kTokens; }
  bool IntegerValued() const { return kind == Kind::kInteger || kind == Kind::kHex; }
  std::string Describe() const;  // "hex, 4 digits, signed, scale 100"

  // One `converters:` entry. Throws config::ConfigError.
  static ValueConverter FromYaml(const config::Section& section, const std::string& name);
};

// The flag names a tokens converter maps, in StatusBits order (bit 0..6 of its value).
const std::vector<std::string>& StatusFlagNames();

}  // namespace standcal::drivers
