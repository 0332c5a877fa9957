#include "standcal/drivers/value_converter.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "number_text.hpp"
#include "standcal/config/section.hpp"

namespace standcal::drivers {

namespace {
std::string Num(double v) { return detail::ShortText(v, 10); }
bool IsDigit(char c) { return c >= '0' && c <= '9'; }
constexpr double kMaxDecimal = 1e15;
int HexValue(char c) {
  if (IsDigit(c)) return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}
// Width in bits of an integer-valued wire word.
int WireBits(const ValueConverter& c) {
  if (c.kind == ValueConverter::Kind::kHex && c.digits > 0) return std::min(64, 4 * c.digits);
  return c.bits;
}
// Smallest and largest wire integer.
void WireRange(const ValueConverter& c, double& lo, double& hi) {
  if ((c.kind == ValueConverter::Kind::kInteger || c.kind == ValueConverter::Kind::kFixed) && c.digits > 0) {
    hi = std::pow(10.0, c.digits) - 1;
    lo = c.is_signed ? -hi : 0;
    return;
  }
  const int b = WireBits(c);
  if (c.is_signed) {
    lo = -std::ldexp(1.0, b - 1);
    hi = std::ldexp(1.0, b - 1) - 1;
  } else {
    lo = 0;
    hi = std::ldexp(1.0, b) - 1;
  }
}
double WireScale(const ValueConverter& c) {
  return c.kind == ValueConverter::Kind::kFixed ? std::pow(10.0, c.decimals) * c.scale : c.scale;
}
std::string Pad(std::string digits, int width) {
  if (static_cast<int>(digits.size()) < width) digits.insert(0, static_cast<size_t>(width) - digits.size(), '0');
  return digits;
}
std::string HexText(uint64_t v, int width, bool upper) {
  return Pad(upper ? fmt::format("{:X}", v) : fmt::format("{:x}", v), width);
}
// Signed decimal integer text with optional '+' and zero padding of the digits.
std::string IntText(long long v, int width, bool plus) {
  std::string d = std::to_string(v < 0 ? -static_cast<unsigned long long>(v) : static_cast<unsigned long long>(v));
  d = Pad(d, width);
  if (v < 0) return "-" + d;
  return plus ? "+" + d : d;
}
}  // namespace

const std::vector<std::string>& StatusFlagNames() {
  static const std::vector<std::string> names = {"enabled", "moving", "in_position", "fault",
                                                 "estop",   "limit",  "homed"};
  return names;
}

Result<std::string> ValueConverter::Format(double value) const {
  if (!std::isfinite(value))
    return MakeError(Error::Code::kInvalidArgument, "value " + Num(value) + " is not a finite number");
  switch (kind) {
    case Kind::kText:
      return MakeError(Error::Code::kInvalidArgument, "converter " + name + " (text) cannot write a number");
    case Kind::kTokens: {
      const auto w = static_cast<uint64_t>(std::max(0.0, value));
      std::string out;
      const auto& flags = StatusFlagNames();
      for (size_t b = 0; b < flags.size(); ++b) {
        if (!((w >> b) & 1)) continue;
        const auto it = tokens.find(flags[b]);
        if (it == tokens.end()) continue;
        out += (out.empty() ? "" : separator) + it->second;
      }
      return out.empty() ? none : out;
    }
    case Kind::kNr3: {
      // "%+.*E" is exactly NR3's shape: sign, one digit, point, digits, E, signed exponent.
      const double w = value * scale;
      if (!(std::abs(w) < kMaxDecimal))
        return MakeError(Error::Code::kInvalidArgument, "value " + Num(value) + " is beyond the +-1e15 an nr3 holds");
      return fmt::format("{:+.{}E}", w, decimals);
    }
    case Kind::kDecimal: {
      // Written in full (no exponent), so bounded: beyond 1e15 the text would
      // not fit and a double has no digits after the point left anyway.
      const double w = value * scale;
      if (!(std::abs(w) < kMaxDecimal))
        return MakeError(Error::Code::kInvalidArgument,
                         "value " + Num(value) + " is beyond the +-1e15 a decimal holds");
      return plus_sign ? fmt::format("{:+.{}f}", w, decimals) : fmt::format("{:.{}f}", w, decimals);
    }
    case Kind::kBinaryAngle: {
      const double turns = value / 360.0;
      const double steps = std::ldexp(1.0, bits);
      double word = std::round((turns - std::floor(turns)) * steps);
      if (word >= steps) word -= steps;  // 360 deg is the 0 word
      auto w = static_cast<uint64_t>(word);
      if (hex_word) return HexText(w, digits, upper);
      long long v = static_cast<long long>(w);
      if (is_signed && word >= steps / 2) v -= static_cast<long long>(steps);
      return IntText(v, digits, plus_sign);
    }
    case Kind::kInteger:
    case Kind::kFixed:
    case Kind::kHex:
      break;
  }
  const double wire = std::round(value * WireScale(*this));
  double lo, hi;
  WireRange(*this, lo, hi);
  if (wire < lo || wire > hi)
    return MakeError(Error::Code::kInvalidArgument, "value " + Num(value) + " is " + Num(wire) + " on the wire; " +
                                                        Describe() + " holds [" + Num(lo) + ", " + Num(hi) + "]");
  const auto v = static_cast<long long>(wire);
  if (kind != Kind::kHex) return IntText(v, digits, plus_sign);
  const int b = WireBits(*this);
  const uint64_t mask = b >= 64 ? ~uint64_t{0} : (uint64_t{1} << b) - 1;
  return HexText(static_cast<uint64_t>(v) & mask, digits, upper);
}

long ValueConverter::Scan(std::string_view in, char stop, double* value, std::string* text, std::string* why) const {
  auto fail = [&](const std::string& expected) -> long {
    if (why) *why = "expected " + expected + " (converter " + name + ")";
    return -1;
  };
  size_t i = 0;
  switch (kind) {
    case Kind::kText: {
      while (i < in.size() && (stop == 0 || in[i] != stop)) ++i;
      if (text) *text = std::string(in.substr(0, i));
      return static_cast<long>(i);
    }
    case Kind::kTokens: {
      while (i < in.size() && (stop == 0 || in[i] != stop)) ++i;
      const std::string_view all = in.substr(0, i);
      uint64_t w = 0;
      size_t at = 0;
      while (at <= all.size()) {
        size_t end = separator.empty() ? std::string_view::npos : all.find(separator, at);
        if (end == std::string_view::npos) end = all.size();
        std::string_view tok = all.substr(at, end - at);
        while (!tok.empty() && tok.front() == ' ') tok.remove_prefix(1);
        while (!tok.empty() && tok.back() == ' ') tok.remove_suffix(1);
        if (!tok.empty()) {
          bool known = std::find(ignore.begin(), ignore.end(), tok) != ignore.end() || (!none.empty() && tok == none);
          const auto& flags = StatusFlagNames();
          if (const auto more = more_tokens.find(std::string(tok)); !known && more != more_tokens.end()) {
            const auto f = std::find(flags.begin(), flags.end(), more->second);
            if (f != flags.end()) w |= uint64_t{1} << (f - flags.begin());
            known = true;
          }
          for (size_t b = 0; b < flags.size() && !known; ++b) {
            const auto it = tokens.find(flags[b]);
            if (it != tokens.end() && it->second == tok) {
              w |= uint64_t{1} << b;
              known = true;
            }
          }
          if (!known && !unknown_tokens_ok) return fail("status tokens; '" + std::string(tok) + "' is not one of them");
        }
        if (end >= all.size()) break;
        at = end + separator.size();
      }
      if (value) *value = static_cast<double>(w);
      return static_cast<long>(i);
    }
    case Kind::kNr3:
    case Kind::kDecimal: {
      while (i < in.size() && in[i] == ' ') ++i;
      const size_t start = i;
      if (i < in.size() && (in[i] == '+' || in[i] == '-')) ++i;
      size_t digits_seen = 0;
      while (i < in.size() && IsDigit(in[i])) ++i, ++digits_seen;
      if (i < in.size() && in[i] == '.') {
        ++i;
        while (i < in.size() && IsDigit(in[i])) ++i, ++digits_seen;
      }
      if (digits_seen == 0) return fail("a decimal number");
      if (i < in.size() && (in[i] == 'e' || in[i] == 'E')) {
        size_t j = i + 1;
        if (j < in.size() && (in[j] == '+' || in[j] == '-')) ++j;
        const size_t d0 = j;
        while (j < in.size() && IsDigit(in[j])) ++j;
        if (j > d0) i = j;
      }
      std::string_view num = in.substr(start, i - start);
      if (num.front() == '+') num.remove_prefix(1);
      double v = 0;
      const auto r = std::from_chars(num.data(), num.data() + num.size(), v);
      // SCPI answers 9.91E37 for "not a number" (SCPI-99 Vol. 1, numeric values):
      // a reading the controller could not make, not an angle.
      if (r.ec == std::errc() && std::abs(v - 9.91e37) < 1e33) return fail("a number, not SCPI's NaN 9.91E+37");
      if (r.ec != std::errc() || !(std::abs(v) < kMaxDecimal)) return fail("a decimal number within +-1e15");
      if (value) *value = v / scale;
      return static_cast<long>(i);
    }
    case Kind::kInteger:
    case Kind::kFixed:
    case Kind::kBinaryAngle:
      if (kind != Kind::kBinaryAngle || !hex_word) {
        while (i < in.size() && in[i] == ' ') ++i;
        bool neg = false;
        if (i < in.size() && (in[i] == '+' || in[i] == '-')) neg = in[i++] == '-';
        const size_t d0 = i;
        unsigned long long v = 0;
        while (i < in.size() && IsDigit(in[i]) && i - d0 < 19) v = v * 10 + static_cast<unsigned>(in[i++] - '0');
        if (i == d0) return fail("a decimal integer");
        if (i < in.size() && IsDigit(in[i])) return fail("an integer of at most 19 digits");
        const double wire = neg ? -static_cast<double>(v) : static_cast<double>(v);
        if (kind == Kind::kBinaryAngle) {
          if (value) *value = wire * 360.0 / std::ldexp(1.0, bits);
        } else if (value) {
          *value = wire / WireScale(*this);
        }
        return static_cast<long>(i);
      }
      [[fallthrough]];
    case Kind::kHex: {
      uint64_t v = 0;
      const size_t want = digits > 0 ? static_cast<size_t>(digits) : 16;
      while (i < in.size() && i < want && HexValue(in[i]) >= 0) v = (v << 4) | static_cast<unsigned>(HexValue(in[i++]));
      if (i == 0 || (digits > 0 && i != want))
        return fail(digits > 0 ? std::to_string(digits) + " hex digits" : "hex digits");
      if (kind == Kind::kBinaryAngle) {
        const double steps = std::ldexp(1.0, bits);
        double word = static_cast<double>(v & ((bits >= 64 ? ~uint64_t{0} : (uint64_t{1} << bits) - 1)));
        if (is_signed && word >= steps / 2) word -= steps;
        if (value) *value = word * 360.0 / steps;
        return static_cast<long>(i);
      }
      const int b = WireBits(*this);
      double wire = static_cast<double>(v);
      if (is_signed && b < 64 && (v >> (b - 1)) & 1) wire -= std::ldexp(1.0, b);
      if (value) *value = wire / WireScale(*this);
      return static_cast<long>(i);
    }
  }
  return fail("a value");
}

double ValueConverter::Resolution() const {
  switch (kind) {
    case Kind::kDecimal:
      return std::pow(10.0, -decimals) / scale;
    case Kind::kNr3:
      // Relative: the step of a number just under 1000 wire units (angles up to 360 deg).
      return std::pow(10.0, 2 - decimals) / std::abs(scale);
    case Kind::kBinaryAngle:
      return 360.0 / std::ldexp(1.0, bits);
    case Kind::kInteger:
    case Kind::kFixed:
    case Kind::kHex:
      return 1.0 / WireScale(*this);
    default:
      return 0;
  }
}

std::string ValueConverter::RangeProblem(double lo, double hi) const {
  if (!Numeric()) return "converter " + name + " (" + Describe() + ") does not hold numbers";
  if (Wraps()) return "";
  for (double v : {lo, hi})
    if (auto r = Format(v); !r.ok())
      return "converter " + name + " (" + Describe() + ") cannot hold " + Num(v) + ": " + r.error().message;
  return "";
}

std::string ValueConverter::Describe() const {
  std::string s;
  switch (kind) {
    case Kind::kDecimal:
      s = "decimal, " + std::to_string(decimals) + " decimals";
      break;
    case Kind::kNr3:
      s = "nr3, " + std::to_string(decimals) + " mantissa decimals";
      break;
    case Kind::kFixed:
      s = "fixed, " + std::to_string(decimals) + " implied decimals";
      break;
    case Kind::kInteger:
      s = "integer";
      break;
    case Kind::kHex:
      s = "hex";
      break;
    case Kind::kBinaryAngle:
      s = "binary_angle, " + std::to_string(bits) + " bits" + (hex_word ? " (hex)" : "");
      break;
    case Kind::kTokens:
      return "tokens";
    case Kind::kText:
      return "text";
  }
  if (digits > 0) s += ", " + std::to_string(digits) + " digits";
  if (kind != Kind::kDecimal && kind != Kind::kNr3 && digits == 0 && kind != Kind::kBinaryAngle)
    s += ", " + std::to_string(WireBits(*this)) + " bits";
  if (is_signed) s += ", signed";
  if (scale != 1) s += ", scale " + Num(scale);
  return s;
}

ValueConverter ValueConverter::FromYaml(const config::Section& s, const std::string& name) {
  ValueConverter c;
  c.name = name;
  const std::string type =
      s.Choice("type", {"decimal", "fixed", "integer", "hex", "binary_angle", "tokens", "text", "nr3"});
  c.kind = type == "decimal"        ? Kind::kDecimal
           : type == "nr3"          ? Kind::kNr3
           : type == "fixed"        ? Kind::kFixed
           : type == "integer"      ? Kind::kInteger
           : type == "hex"          ? Kind::kHex
           : type == "binary_angle" ? Kind::kBinaryAngle
           : type == "tokens"       ? Kind::kTokens
                                    : Kind::kText;
  switch (c.kind) {
    case Kind::kDecimal:
      s.RejectUnknownKeys({"type", "decimals", "scale", "plus_sign"});
      c.decimals = static_cast<int>(s.Integer("decimals", 4, 0, 12));
      break;
    case Kind::kNr3:
      s.RejectUnknownKeys({"type", "decimals", "scale"});
      c.decimals = static_cast<int>(s.Integer("decimals", 8, 1, 15));
      break;
    case Kind::kFixed:
      s.RejectUnknownKeys({"type", "decimals", "digits", "signed", "plus_sign"});
      c.decimals = static_cast<int>(s.Integer("decimals", std::nullopt, 0, 9));
      break;
    case Kind::kInteger:
      s.RejectUnknownKeys({"type", "digits", "signed", "scale", "bits", "plus_sign"});
      break;
    case Kind::kHex:
      s.RejectUnknownKeys({"type", "digits", "signed", "scale", "bits", "upper"});
      break;
    case Kind::kBinaryAngle:
      s.RejectUnknownKeys({"type", "bits", "signed", "word", "digits", "upper", "plus_sign"});
      break;
    case Kind::kTokens:
      s.RejectUnknownKeys({"type", "tokens", "separator", "ignore", "none", "unknown"});
      break;
    case Kind::kText:
      s.RejectUnknownKeys({"type"});
      return c;
  }
  if (c.kind == Kind::kTokens) {
    const config::Section t = s.Child("tokens");
    t.RejectUnknownKeys({"enabled", "moving", "in_position", "fault", "estop", "limit", "homed"});
    if (!t.IsDefined())
      s.Fail("tokens", "required: flag: TOKEN pairs (enabled, moving, in_position, fault, estop, limit, homed)");
    // A flag's token, or a list of them (a controller showing several codes
    // for one condition, e.g. the warning flags that all mean "fault").
    auto taken = [&](const std::string& tok) -> std::string {
      for (const auto& [other, v] : c.tokens)
        if (v == tok) return other;
      const auto it = c.more_tokens.find(tok);
      return it == c.more_tokens.end() ? "" : it->second;
    };
    for (const auto& f : StatusFlagNames())
      if (t.Has(f)) {
        std::vector<std::string> list;
        const YAML::Node n = t.node()[f];
        if (n.IsSequence()) {
          for (const auto& e : n) {
            if (!e.IsScalar()) t.Fail(f, "expected a token or a list of tokens");
            list.push_back(e.Scalar());
          }
          if (list.empty()) t.Fail(f, "must not be an empty list");
        } else {
          list.push_back(t.String(f));
        }
        for (const std::string& tok : list) {
          if (tok.empty()) t.Fail(f, "must not be empty");
          if (auto other = taken(tok); !other.empty()) t.Fail(f, "token '" + tok + "' is also the token of " + other);
          if (!c.tokens.count(f))
            c.tokens[f] = tok;  // the first is the one written
          else
            c.more_tokens[tok] = f;
        }
      }
    if (c.tokens.empty()) s.Fail("tokens", "expected at least one flag: TOKEN pair");
    c.separator = s.String("separator", ",");
    if (s.Has("ignore")) {
      const YAML::Node n = s.node()["ignore"];
      if (!n.IsSequence()) s.Fail("ignore", "expected a list of tokens that carry no flag");
      for (const auto& e : n) {
        if (!e.IsScalar() || e.Scalar().empty()) s.Fail("ignore", "expected a list of non-empty tokens");
        c.ignore.push_back(e.Scalar());
      }
    }
    c.none = s.String("none", "");
    if (!c.none.empty() && !taken(c.none).empty())
      s.Fail("none", "'" + c.none + "' is also the token of " + taken(c.none));
    c.unknown_tokens_ok = s.Choice("unknown", {"error", "ignore"}, "error") == "ignore";
    for (const auto& [f, tok] : c.tokens)
      if (!c.separator.empty() && tok.find(c.separator) != std::string::npos)
        s.Fail("separator", "appears inside the token '" + tok + "' of " + f);
    for (const auto& [tok, f] : c.more_tokens)
      if (!c.separator.empty() && tok.find(c.separator) != std::string::npos)
        s.Fail("separator", "appears inside the token '" + tok + "' of " + f);
    return c;
  }
  c.plus_sign = s.Has("plus_sign") && s.Boolean("plus_sign");
  if (c.kind == Kind::kDecimal || c.kind == Kind::kNr3) {
    c.scale = s.Number("scale", 1.0);
    if (!(std::abs(c.scale) >= 1e-9 && std::abs(c.scale) <= 1e9))
      s.Fail("scale", "must be 1e-9 <= |scale| <= 1e9 (wire units per value unit)");
    return c;
  }
  c.is_signed = s.Has("signed") && s.Boolean("signed");
  if (c.kind == Kind::kBinaryAngle) {
    c.bits = static_cast<int>(s.Integer("bits", std::nullopt, 8, 32));
    c.hex_word = s.Choice("word", {"hex", "decimal"}, "hex") == "hex";
    const int def = c.hex_word && c.bits % 4 == 0 ? c.bits / 4 : 0;
    c.digits = static_cast<int>(s.Integer("digits", def, 0, 16));
    if (c.hex_word && c.digits > 0 && 4 * c.digits < c.bits)
      s.Fail("digits",
             "too few for a " + std::to_string(c.bits) + "-bit word: need " + std::to_string((c.bits + 3) / 4));
    c.upper = !s.Has("upper") || s.Boolean("upper");
    return c;
  }
  if (c.kind == Kind::kHex) {
    c.digits = static_cast<int>(s.Integer("digits", 0, 0, 15));
    c.upper = !s.Has("upper") || s.Boolean("upper");
    if (c.is_signed && c.digits == 0 && !s.Has("bits"))
      s.Fail("digits", "a signed hex value needs its width: digits (4 bits each) or bits");
  } else {
    c.digits = static_cast<int>(s.Integer("digits", 0, 0, 18));
  }
  if (c.kind != Kind::kFixed) {
    if (s.Has("bits") && c.digits > 0) s.Fail("bits", "give digits or bits, not both");
    c.bits = static_cast<int>(s.Integer("bits", 32, 2, 62));
    c.scale = s.Number("scale", 1.0);
    if (!(std::abs(c.scale) >= 1e-9 && std::abs(c.scale) <= 1e9))
      s.Fail("scale", "must be 1e-9 <= |scale| <= 1e9 (wire counts per value unit, e.g. counts per degree)");
  }
  return c;
}

}  // namespace standcal::drivers
