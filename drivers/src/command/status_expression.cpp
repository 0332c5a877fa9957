#include "standcal/drivers/status_expression.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "standcal/drivers/value_converter.hpp"

namespace standcal::drivers {

namespace {

bool IsNameChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.';
}
bool AllDigits(const std::string& s) {
  return !s.empty() && s.size() <= 2 && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}
int AxisOfWord(const std::string& word) {
  if (word.rfind("alpha.", 0) == 0) return 0;
  if (word.rfind("beta.", 0) == 0) return 1;
  return -1;
}

uint64_t WordBits(const std::map<std::string, double>& words, const std::string& word) {
  const auto it = words.find(word);
  if (it == words.end() || !std::isfinite(it->second)) return 0;
  const double v = std::clamp(it->second, -9.2e18, 9.2e18);
  return static_cast<uint64_t>(static_cast<int64_t>(std::llround(v)));
}

class Parser {
 public:
  Parser(const std::string& text, const std::map<std::string, StatusAtom>& bits) : t_(text), bits_(bits) {}

  std::optional<StatusExpression> Run(std::string* error) {
    auto e = Expr();
    Space();
    if (e && at_ != t_.size()) Fail("unexpected '" + t_.substr(at_) + "'");
    if (!error_.empty()) {
      if (error) *error = error_;
      return std::nullopt;
    }
    return e;
  }

 private:
  void Space() {
    while (at_ < t_.size() && (t_[at_] == ' ' || t_[at_] == '\t')) ++at_;
  }
  void Fail(const std::string& why) {
    if (error_.empty()) error_ = why + " (at character " + std::to_string(at_ + 1) + " of '" + t_ + "')";
  }
  std::optional<StatusExpression> Expr() {
    Space();
    const size_t start = at_;
    while (at_ < t_.size() && IsNameChar(t_[at_])) ++at_;
    const std::string name = t_.substr(start, at_ - start);
    if (name.empty()) {
      Fail("expected a bit (a name from bits:, a bit number, WORD.N) or any( / all( / not(");
      return std::nullopt;
    }
    Space();
    if (at_ < t_.size() && t_[at_] == '(') {
      StatusExpression e;
      if (name == "any")
        e.kind = StatusExpression::Kind::kAny;
      else if (name == "all")
        e.kind = StatusExpression::Kind::kAll;
      else if (name == "not")
        e.kind = StatusExpression::Kind::kNot;
      else {
        Fail("unknown function " + name + "(; allowed: any(...), all(...), not(...)");
        return std::nullopt;
      }
      ++at_;
      while (true) {
        auto arg = Expr();
        if (!arg) return std::nullopt;
        e.args.push_back(std::move(*arg));
        Space();
        if (at_ < t_.size() && t_[at_] == ',') {
          ++at_;
          continue;
        }
        if (at_ < t_.size() && t_[at_] == ')') {
          ++at_;
          break;
        }
        Fail("expected ',' or ')'");
        return std::nullopt;
      }
      if (e.kind == StatusExpression::Kind::kNot && e.args.size() != 1) {
        Fail("not(...) takes one argument");
        return std::nullopt;
      }
      return e;
    }
    return Atom(name);
  }
  std::optional<StatusExpression> Atom(const std::string& name) {
    StatusExpression e;
    if (AllDigits(name)) {
      e.atom.word = "status";
      e.atom.bit = std::stoi(name);
    } else if (const size_t dot = name.rfind('.'); dot != std::string::npos) {
      const std::string word = name.substr(0, dot), last = name.substr(dot + 1);
      if (word.empty() || word.front() == '.' || word.back() == '.') {
        Fail("'" + name + "' is not WORD.BIT");
        return std::nullopt;
      }
      e.atom.word = word;
      if (AllDigits(last)) {
        e.atom.bit = std::stoi(last);
      } else {
        const auto& flags = StatusFlagNames();
        const auto it = std::find(flags.begin(), flags.end(), last);
        if (it == flags.end()) {
          Fail("'" + name + "': after the word comes a bit number (0..63) or a tokens flag (enabled, moving, " +
               "in_position, fault, estop, limit, homed)");
          return std::nullopt;
        }
        e.atom.bit = static_cast<int>(it - flags.begin());
      }
      e.atom.axis = AxisOfWord(word);
    } else {
      const auto it = bits_.find(name);
      if (it == bits_.end()) {
        std::string known;
        for (const auto& [n, a] : bits_) known += (known.empty() ? "" : ", ") + n;
        Fail("unknown bit '" + name + "'" + (known.empty() ? "; name bits under bits:" : "; bits: has " + known));
        return std::nullopt;
      }
      e.atom = it->second;
    }
    if (e.atom.bit < 0 || e.atom.bit > 63) {
      Fail("bit " + std::to_string(e.atom.bit) + " of '" + name + "' is not 0..63");
      return std::nullopt;
    }
    return e;
  }

  const std::string& t_;
  const std::map<std::string, StatusAtom>& bits_;
  size_t at_ = 0;
  std::string error_;
};

}  // namespace

std::string StatusAtom::Text() const { return word + "." + std::to_string(bit); }

bool StatusExpression::Eval(const std::map<std::string, double>& words) const {
  switch (kind) {
    case Kind::kAtom:
      return ((WordBits(words, atom.word) >> atom.bit) & 1u) != 0;
    case Kind::kAny:
      return std::any_of(args.begin(), args.end(), [&](const StatusExpression& a) { return a.Eval(words); });
    case Kind::kAll:
      return std::all_of(args.begin(), args.end(), [&](const StatusExpression& a) { return a.Eval(words); });
    case Kind::kNot:
      return !args.front().Eval(words);
  }
  return false;
}

void StatusExpression::Words(std::set<std::string>& out) const {
  if (kind == Kind::kAtom) out.insert(atom.word);
  for (const auto& a : args) a.Words(out);
}

void StatusExpression::Assign(bool value, const std::array<bool, 2>& per_axis,
                              std::map<std::string, double>& words) const {
  switch (kind) {
    case Kind::kAtom: {
      const bool v = atom.axis >= 0 ? per_axis[static_cast<size_t>(atom.axis)] : value;
      uint64_t w = WordBits(words, atom.word);
      if (v)
        w |= uint64_t{1} << atom.bit;
      else
        w &= ~(uint64_t{1} << atom.bit);
      words[atom.word] = static_cast<double>(w);
      return;
    }
    case Kind::kAny:
    case Kind::kAll:
      // Each argument carries the flag itself (for its axis, if it has one):
      // any(a, b) of "moving" is a = alpha moving, b = beta moving.
      for (const auto& a : args) a.Assign(value, per_axis, words);
      return;
    case Kind::kNot:
      args.front().Assign(!value, {!per_axis[0], !per_axis[1]}, words);
      return;
  }
}

std::string StatusExpression::Text() const {
  if (kind == Kind::kAtom) return atom.Text();
  std::string s = kind == Kind::kAny ? "any(" : kind == Kind::kAll ? "all(" : "not(";
  for (size_t i = 0; i < args.size(); ++i) s += (i ? ", " : "") + args[i].Text();
  return s + ")";
}

std::optional<StatusExpression> StatusExpression::Parse(const std::string& text,
                                                        const std::map<std::string, StatusAtom>& bits,
                                                        std::string* error) {
  return Parser(text, bits).Run(error);
}

}  // namespace standcal::drivers
