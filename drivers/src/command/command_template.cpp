#include "standcal/drivers/command_template.hpp"

#include <fmt/format.h>
#include <cmath>
#include <cstdio>

namespace standcal::drivers {

namespace {
constexpr const char* kNames[kTemplateValues] = {"address",    "alpha", "beta", "status",
                                                 "fault_code", "code",  "text", "ignore"};
ValueConverter BuiltIn(const std::string& name) {
  ValueConverter c;
  c.name = name;
  if (name == "text") {
    c.kind = ValueConverter::Kind::kText;
  } else {
    c.kind = ValueConverter::Kind::kInteger;
    c.is_signed = true;
    c.bits = 32;
  }
  return c;
}
}  // namespace

const char* ToString(TemplateValue v) { return kNames[static_cast<size_t>(v)]; }

bool CommandTemplate::Compile(const std::string& text, const std::map<std::string, ValueConverter>& converters,
                              CommandTemplate& out, std::string* error) {
  auto fail = [&](const std::string& e) {
    if (error) *error = e;
    return false;
  };
  CommandTemplate t;
  t.text_ = text;
  std::string literal;
  auto flush = [&] {
    if (literal.empty()) return;
    Part p;
    p.literal = literal;
    t.parts_.push_back(p);
    literal.clear();
  };
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '}') {
      if (i + 1 < text.size() && text[i + 1] == '}') {
        literal += '}';
        ++i;
        continue;
      }
      return fail("a lone '}' at character " + std::to_string(i + 1) + " (write '}}' for a literal brace)");
    }
    if (c != '{') {
      literal += c;
      continue;
    }
    if (i + 1 < text.size() && text[i + 1] == '{') {
      literal += '{';
      ++i;
      continue;
    }
    const size_t close = text.find('}', i);
    if (close == std::string::npos) return fail("'{' at character " + std::to_string(i + 1) + " is not closed");
    const std::string inside = text.substr(i + 1, close - i - 1);
    const size_t colon = inside.find(':');
    std::string name = inside.substr(0, colon);
    std::string conv = colon == std::string::npos ? "" : inside.substr(colon + 1);
    // {status.NAME}: a status word of its own name (several words, per-axis words).
    std::string word;
    if (name.rfind("status.", 0) == 0) {
      word = name.substr(7);
      name = "status";
      const bool ok = !word.empty() && word.front() != '.' && word.back() != '.' &&
                      word.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.") ==
                          std::string::npos;
      if (!ok) return fail("{status." + word + "}: a word's name is letters, digits, _ and . (e.g. {status.drive})");
    }
    size_t v = 0;
    while (v < kTemplateValues && name != kNames[v]) ++v;
    if (v == kTemplateValues) {
      if (name == "axis" || name == "angle")
        return fail("{" + name + "} belongs to an exchange with each_axis: true (it is the axis's name / angle)");
      return fail("unknown value {" + name +
                  "}; allowed: address, alpha, beta, status, status.NAME, fault_code, code, text, ignore (and in an "
                  "each_axis exchange axis, angle)");
    }
    const auto which = static_cast<TemplateValue>(v);
    if (which == TemplateValue::kStatus && word.empty()) word = "status";
    if (conv.empty()) {
      if (which == TemplateValue::kIgnore) return fail("{ignore} needs a converter: {ignore:NAME}");
      conv = (which == TemplateValue::kAlpha || which == TemplateValue::kBeta) ? "angle" : name;
    }
    Part p;
    p.is_value = true;
    p.value = which;
    p.word = word;
    const auto it = converters.find(conv);
    if (it != converters.end()) {
      p.converter = it->second;
    } else if (conv == "integer" || conv == "text" || conv == "address" || conv == "fault_code" || conv == "code") {
      p.converter = BuiltIn(conv == "text" ? "text" : "integer");
    } else {
      return fail("{" + inside + "} needs the converter '" + conv + "': define converters." + conv +
                  " or name one with {" + name + ":NAME}");
    }
    const bool text_value = which == TemplateValue::kText;
    // {ignore:NAME} reads anything its converter reads (a word of text too).
    if (which != TemplateValue::kIgnore && text_value != (p.converter.kind == ValueConverter::Kind::kText))
      return fail(
          "{" + inside + "}: " +
          (text_value ? "text needs a text converter" : "converter " + conv + " is text; " + name + " needs a number"));
    if (p.converter.kind == ValueConverter::Kind::kTokens && which != TemplateValue::kStatus &&
        which != TemplateValue::kIgnore)
      return fail("{" + inside + "}: a tokens converter can only read the status");
    flush();
    if (!t.parts_.empty() && t.parts_.back().is_value)
      return fail("{" + inside + "} follows another value directly: put a literal between them so a reply can be read");
    t.parts_.push_back(p);
    i = close;
  }
  flush();
  out = std::move(t);
  return true;
}

Result<std::string> CommandTemplate::Format(const TemplateValues& values) const {
  std::string out;
  for (const Part& p : parts_) {
    if (!p.is_value) {
      out += p.literal;
      continue;
    }
    if (p.value == TemplateValue::kText) {
      out += values.text;
      continue;
    }
    double x = 0;
    if (p.value == TemplateValue::kStatus && p.word != "status") {
      const auto it = values.words.find(p.word);
      if (it == values.words.end())
        return MakeError(Error::Code::kInvalidArgument, "no value for {status." + p.word + "}");
      x = it->second;
    } else if (p.value == TemplateValue::kIgnore && !values.Has(p.value)) {
      // A value the reader drops: the simulator writes a neutral one.
      if (p.converter.kind == ValueConverter::Kind::kText) continue;
      x = 0;
    } else {
      if (!values.Has(p.value))
        return MakeError(Error::Code::kInvalidArgument, std::string("no value for {") + ToString(p.value) + "}");
      x = values.Get(p.value);
    }
    auto r = p.converter.Format(x);
    if (!r.ok())
      return MakeError(Error::Code::kInvalidArgument, std::string(ToString(p.value)) + ": " + r.error().message);
    out += *r;
  }
  return out;
}

bool CommandTemplate::Match(std::string_view line, TemplateValues& out, std::string* why) const {
  size_t at = 0;
  for (size_t k = 0; k < parts_.size(); ++k) {
    const Part& p = parts_[k];
    const std::string_view rest = line.substr(at);
    if (!p.is_value) {
      if (rest.substr(0, p.literal.size()) != p.literal) {
        if (why) *why = "at byte " + std::to_string(at + 1) + ": expected '" + ShowBytes(p.literal) + "'";
        return false;
      }
      at += p.literal.size();
      continue;
    }
    const char stop = k + 1 < parts_.size() ? parts_[k + 1].literal[0] : 0;
    double v = 0;
    std::string text, expected;
    const long n = p.converter.Scan(rest, stop, &v, &text, &expected);
    if (n < 0) {
      if (why) *why = "at byte " + std::to_string(at + 1) + ": " + std::string(ToString(p.value)) + ": " + expected;
      return false;
    }
    if (p.value == TemplateValue::kText)
      out.text = text;
    else if (p.value == TemplateValue::kStatus) {
      out.words[p.word] = v;
      if (p.word == "status") out.Set(p.value, v);
    } else if (p.value != TemplateValue::kIgnore)
      out.Set(p.value, v);
    at += static_cast<size_t>(n);
  }
  if (at != line.size()) {
    if (why)
      *why = "at byte " + std::to_string(at + 1) + ": unexpected '" + ShowBytes(line.substr(at)) + "' after the reply";
    return false;
  }
  return true;
}

bool CommandTemplate::Uses(TemplateValue v) const { return ConverterOf(v) != nullptr; }

std::vector<std::pair<std::string, const ValueConverter*>> CommandTemplate::Words() const {
  std::vector<std::pair<std::string, const ValueConverter*>> out;
  for (const Part& p : parts_)
    if (p.is_value && p.value == TemplateValue::kStatus) out.emplace_back(p.word, &p.converter);
  return out;
}

const ValueConverter* CommandTemplate::ConverterOf(TemplateValue v) const {
  for (const Part& p : parts_)
    if (p.is_value && p.value == v) return &p.converter;
  return nullptr;
}

std::string ShowBytes(std::string_view b, size_t max) {
  static const char* kCtl[32] = {"NUL", "SOH", "STX", "ETX", "EOT", "ENQ", "ACK", "BEL", "BS",  "TAB", "LF",
                                 "VT",  "FF",  "CR",  "SO",  "SI",  "DLE", "DC1", "DC2", "DC3", "DC4", "NAK",
                                 "SYN", "ETB", "CAN", "EM",  "SUB", "ESC", "FS",  "GS",  "RS",  "US"};
  std::string s;
  for (size_t i = 0; i < b.size(); ++i) {
    if (i == max) return s + "...";
    const auto c = static_cast<unsigned char>(b[i]);
    if (c < 32) {
      s += std::string("<") + kCtl[c] + ">";
    } else if (c >= 127) {
      s += fmt::format("<0x{:02X}>", c);
    } else {
      s += static_cast<char>(c);
    }
  }
  return s;
}

}  // namespace standcal::drivers
