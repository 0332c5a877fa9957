// Loading a command-set description from YAML (docs/protocols.md §5): every
// key, its allowed values and defaults, each_axis expansion, and the refusal
// of what can never work, naming the file and the key.
#include <set>

#include "command_set_check.hpp"
#include "standcal/config/section.hpp"
#include "standcal/drivers/command_set.hpp"
#include "standcal/drivers/description_file.hpp"

namespace standcal::drivers {

namespace {

constexpr const char* kOpNames[kCommandOps] = {"enable",        "disable",     "move",       "stop",
                                               "read_encoders", "read_status", "read_state", "fault_reset",
                                               "estop_reset",   "home"};
constexpr const char* kAxisNames[2] = {"alpha", "beta"};

ErrorClass ClassChoice(const config::Section& s, const std::string& key, ErrorClass def) {
  const std::string c = s.Choice(key, {"transient", "refused", "fatal", "ignore"}, ToString(def));
  return c == "transient" ? ErrorClass::kTransient
         : c == "fatal"   ? ErrorClass::kFatal
         : c == "ignore"  ? ErrorClass::kIgnore
                          : ErrorClass::kRefused;
}

// A `{number: text}` mapping (fault codes).
std::map<long, std::string> CodeTexts(const config::Section& parent, const std::string& key) {
  std::map<long, std::string> out;
  if (!parent.Has(key)) return out;
  const config::Section s = parent.Child(key);
  for (const auto& kv : s.node()) {
    long code = 0;
    if (!kv.first.IsScalar() || !YAML::convert<long>::decode(kv.first, code))
      s.Fail("", "keys must be integer codes, e.g. {1: following error}");
    if (!kv.second.IsScalar()) s.Fail(kv.first.Scalar(), "expected the code's text");
    out[code] = kv.second.Scalar();
  }
  return out;
}

// Error codes: `{3: text}` or `{5: {text: busy, class: transient}}`.
std::map<long, ErrorCodeInfo> ErrorCodes(const config::Section& parent, const std::string& key) {
  std::map<long, ErrorCodeInfo> out;
  if (!parent.Has(key)) return out;
  const config::Section s = parent.Child(key);
  if (!s.node().IsMap()) parent.Fail(key, "expected {code: text} or {code: {text, class}}");
  for (const auto& kv : s.node()) {
    long code = 0;
    if (!kv.first.IsScalar() || !YAML::convert<long>::decode(kv.first, code))
      s.Fail("", "keys must be integer codes, e.g. {5: busy} or {5: {text: busy, class: transient}}");
    ErrorCodeInfo info;
    const std::string k = kv.first.Scalar();
    if (kv.second.IsMap()) {
      const config::Section c = s.Child(k);
      c.RejectUnknownKeys({"text", "class"});
      info.text = c.String("text", "");
      if (c.Has("class")) info.error_class = ClassChoice(c, "class", ErrorClass::kRefused);
    } else if (kv.second.IsScalar()) {
      info.text = kv.second.Scalar();
    } else {
      s.Fail(k, "expected the code's text or {text, class}");
    }
    out[code] = info;
  }
  return out;
}

std::string Show(const std::string& bytes) { return ShowBytes(bytes); }

// A template can never work when it holds a line end: a command would end
// there for the controller; a reply holding the reply terminator is cut
// there by the link and can never match.
void CheckSendText(const config::Section& s, const std::string& key, const std::string& text,
                   const std::string& terminator) {
  for (const char c : {'\r', '\n'})
    if (text.find(c) != std::string::npos)
      s.Fail(key, "contains " + std::string(c == '\r' ? "a CR (\\r)" : "an LF (\\n)") + " in '" + Show(text) +
                      "': a command is one line; the send terminator ('" + Show(terminator) +
                      "') is added by the driver");
  if (text.find(terminator) != std::string::npos)
    s.Fail(key, "contains the send terminator '" + Show(terminator) + "' in '" + Show(text) +
                    "': the controller would take the command as ending there");
}
void CheckReplyText(const config::Section& s, const std::string& key, const std::string& text,
                    const std::string& terminator) {
  if (text.find(terminator) != std::string::npos)
    s.Fail(key, "contains the reply terminator '" + Show(terminator) + "' in '" + Show(text) +
                    "': the driver cuts replies at the terminator, so this can never match (a reply of several "
                    "lines is a list: reply: [line 1, line 2])");
}

CommandTemplate Compile(const config::Section& s, const std::string& key, const std::string& text,
                        const std::string& prefix, const std::map<std::string, ValueConverter>& converters) {
  CommandTemplate t;
  std::string error;
  if (!CommandTemplate::Compile(prefix + text, converters, t, &error))
    s.Fail(key, error + (prefix.empty() ? "" : " (with the prefix '" + prefix + "')"));
  if (t.empty()) s.Fail(key, "must not be empty (a reply with no bytes cannot be told from silence)");
  return t;
}

// An each_axis template written out for one axis: {axis} becomes the axis's
// name, {angle} its angle ({alpha} / {beta}), {status} and {status.NAME} its
// words alpha.status / alpha.NAME.
std::string ForAxis(const config::Section& s, const std::string& key, const std::string& text, int axis,
                    const std::string& axis_name) {
  const std::string ax = kAxisNames[axis];
  std::string out;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if ((c == '{' || c == '}') && i + 1 < text.size() && text[i + 1] == c) {
      out += c;
      out += c;
      ++i;
      continue;
    }
    if (c != '{') {
      out += c;
      continue;
    }
    const size_t close = text.find('}', i);
    if (close == std::string::npos) {
      out += text.substr(i);  // the template compiler says what is wrong
      break;
    }
    const std::string inside = text.substr(i + 1, close - i - 1);
    const size_t colon = inside.find(':');
    const std::string name = inside.substr(0, colon), rest = colon == std::string::npos ? "" : inside.substr(colon);
    if (name == "axis") {
      if (!rest.empty()) s.Fail(key, "{axis} takes no converter: it is the axis's name from axes:");
      out += axis_name;  // checked at load: no braces
    } else if (name == "angle") {
      out += "{" + ax + rest + "}";
    } else if (name == "status") {
      out += "{status." + ax + ".status" + rest + "}";
    } else if (name.rfind("status.", 0) == 0) {
      out += "{status." + ax + "." + name.substr(7) + rest + "}";
    } else {
      out += "{" + inside + "}";
    }
    i = close;
  }
  return out;
}

std::vector<std::string> ReplyLines(const config::Section& e) {
  std::vector<std::string> lines;
  const YAML::Node n = e.node()["reply"];
  if (n.IsSequence()) {
    if (n.size() == 0) e.Fail("reply", "an empty list: give the reply's lines, or silent: true for no reply");
    for (size_t k = 0; k < n.size(); ++k) {
      if (!n[k].IsScalar()) e.Fail("reply[" + std::to_string(k + 1) + "]", "expected one line's template");
      lines.push_back(n[k].Scalar());
    }
  } else {
    lines.push_back(e.String("reply"));
  }
  return lines;
}

struct Prefixes {
  std::string send, reply;
};

// One exchange mapping, expanded per axis when each_axis is set.
void ReadExchange(const config::Section& e, const std::string& where, CommandSet& c, const Prefixes& prefix,
                  CommandOperation& op) {
  if (!e.node().IsMap()) e.Fail("", "expected an exchange {send, reply} (or {send, silent: true})");
  e.RejectUnknownKeys(
      {"send", "reply", "silent", "each_axis", "timeout_ms", "await_motion", "check_errors", "terminate"});
  if (!e.Has("send")) e.Fail("send", "required: the command");
  CommandExchange x;
  x.silent = e.Boolean("silent", false);
  x.terminate = e.Boolean("terminate", true);
  x.await_motion = e.Boolean("await_motion", false);
  x.check_errors = e.Boolean("check_errors", false);
  if (x.silent && e.Has("reply"))
    e.Fail("reply", "silent: true says the controller answers nothing; drop reply (or silent)");
  if (!x.silent && !e.Has("reply"))
    e.Fail("reply",
           "required: what the controller answers (an acknowledgement at least: a command without one cannot be "
           "told from a lost one); for a set command that answers nothing write silent: true (errors then come "
           "from error_queue with check_errors: true)");
  if (x.await_motion && x.silent) e.Fail("await_motion", "needs a reply: the reply is what says the motion ended");
  if (x.await_motion && !e.Has("timeout_ms"))
    e.Fail("timeout_ms",
           "required with await_motion: the reply comes only when the move ended, so give the "
           "longest move's time (e.g. 120000)");
  if (e.Has("timeout_ms")) x.timeout_ms = static_cast<int>(e.Integer("timeout_ms", std::nullopt, 1, 3600000));
  const bool each = e.Boolean("each_axis", false);
  if (each && (c.axes[0].empty() || c.axes[1].empty()))
    e.Fail("each_axis", "needs axes: {alpha: NAME, beta: NAME}: the value of {axis} for each axis");
  const std::string send = e.String("send");
  CheckSendText(e, "send", prefix.send + send, c.send_terminator);
  const std::vector<std::string> lines = x.silent ? std::vector<std::string>{} : ReplyLines(e);
  const bool list = e.Has("reply") && e.node()["reply"].IsSequence();
  for (size_t k = 0; k < lines.size(); ++k)
    CheckReplyText(e, list ? "reply[" + std::to_string(k + 1) + "]" : "reply", lines[k], c.reply_terminator);
  for (int axis : each ? std::vector<int>{0, 1} : std::vector<int>{-1}) {
    CommandExchange y = x;
    y.axis = axis;
    y.key = where;
    auto text = [&](const std::string& key, const std::string& t) {
      return axis >= 0 ? ForAxis(e, key, t, axis, c.axes[static_cast<size_t>(axis)]) : t;
    };
    y.send = Compile(e, "send", text("send", send), prefix.send, c.converters);
    for (size_t k = 0; k < lines.size(); ++k) {
      const std::string key = list ? "reply[" + std::to_string(k + 1) + "]" : "reply";
      y.reply.push_back(Compile(e, key, text(key, lines[k]), prefix.reply, c.converters));
    }
    op.exchanges.push_back(std::move(y));
  }
}

void ReadOperations(const config::Section& s, CommandSet& c, const Prefixes& prefix) {
  const config::Section ops = s.Child("operations");
  if (!ops.IsDefined()) s.Fail("operations", "required: the controller's commands (move, stop, read_status, ...)");
  if (!ops.node().IsMap()) s.Fail("operations", "expected a mapping: operation name -> exchange or list of exchanges");
  for (const auto& kv : ops.node()) {
    if (!kv.first.IsScalar()) ops.Fail("", "operation names must be plain names");
    bool known = false;
    for (const char* n : kOpNames) known = known || kv.first.Scalar() == n;
    if (!known)
      ops.Fail(kv.first.Scalar(),
               "unknown operation; allowed: enable, disable, move, stop, read_encoders, "
               "read_status, read_state, fault_reset, estop_reset, home");
  }
  for (size_t i = 0; i < kCommandOps; ++i) {
    if (!ops.Has(kOpNames[i])) continue;
    CommandOperation& op = c.ops[i];
    op.present = true;
    const std::string name = std::string("operations.") + kOpNames[i];
    const YAML::Node n = ops.node()[kOpNames[i]];
    if (n.IsSequence()) {
      if (n.size() == 0) ops.Fail(kOpNames[i], "an empty list: give at least one exchange {send, reply}");
      for (size_t k = 0; k < n.size(); ++k) {
        const std::string item = std::string(kOpNames[i]) + "[" + std::to_string(k + 1) + "]";
        ReadExchange(config::Section(s.file(), ops.KeyPath(item), n[k]), name + "[" + std::to_string(k + 1) + "]", c,
                     prefix, op);
      }
    } else {
      ReadExchange(ops.Child(kOpNames[i]), name, c, prefix, op);
    }
  }
}

void ReadAxes(const config::Section& s, CommandSet& c) {
  if (!s.Has("axes")) return;
  const config::Section a = s.Child("axes");
  if (!a.node().IsMap()) s.Fail("axes", "expected {alpha: NAME, beta: NAME}: how the controller names each axis");
  a.RejectUnknownKeys({"alpha", "beta"});
  for (int k = 0; k < 2; ++k) {
    const std::string v = a.String(kAxisNames[k]);
    if (v.empty() || v.find_first_of("{}\r\n") != std::string::npos || v.find(c.send_terminator) != std::string::npos)
      a.Fail(kAxisNames[k], "must be the axis's name or number as the controller writes it (no braces or line ends)");
    c.axes[static_cast<size_t>(k)] = v;
  }
  if (c.axes[0] == c.axes[1]) a.Fail("beta", "is the same as alpha ('" + c.axes[0] + "')");
}

void ReadStatusFlags(const config::Section& s, CommandSet& c) {
  if (s.Has("bits")) {
    const config::Section b = s.Child("bits");
    if (!b.node().IsMap()) s.Fail("bits", "expected NAME: BIT or NAME: {word, bit, axis}");
    for (const auto& kv : b.node()) {
      if (!kv.first.IsScalar()) b.Fail("", "bit names must be plain names");
      const std::string name = kv.first.Scalar();
      const bool ok = !name.empty() && !(name[0] >= '0' && name[0] <= '9') &&
                      name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") ==
                          std::string::npos &&
                      name != "any" && name != "all" && name != "not";
      if (!ok) b.Fail(name, "a bit's name is letters, digits and _ (not starting with a digit; not any, all, not)");
      StatusAtom atom;
      if (kv.second.IsMap()) {
        const config::Section e = b.Child(name);
        e.RejectUnknownKeys({"word", "bit", "axis"});
        atom.word = e.String("word", "status");
        atom.bit = static_cast<int>(e.Integer("bit", std::nullopt, 0, 63));
        if (atom.word.rfind("alpha.", 0) == 0) atom.axis = 0;
        if (atom.word.rfind("beta.", 0) == 0) atom.axis = 1;
        if (e.Has("axis")) atom.axis = e.Choice("axis", {"alpha", "beta"}) == "alpha" ? 0 : 1;
      } else {
        atom.bit = static_cast<int>(b.Integer(name, std::nullopt, 0, 63));
      }
      c.bits[name] = atom;
    }
  }
  if (!s.Has("status_flags")) return;
  if (s.Has("status_bits"))
    s.Fail("status_flags", "give status_bits (one bit of {status} per flag) or status_flags (expressions), not both");
  const config::Section f = s.Child("status_flags");
  f.RejectUnknownKeys({"enabled", "moving", "in_position", "fault", "estop", "limit", "homed"});
  const auto& names = StatusFlagNames();
  for (size_t k = 0; k < names.size(); ++k) {
    if (!f.Has(names[k])) continue;
    const std::string text = f.String(names[k]);
    std::string error;
    auto e = StatusExpression::Parse(text, c.bits, &error);
    if (!e) f.Fail(names[k], error);
    c.status_flags[k] = std::move(e);
  }
  if (!c.status_flags[1])
    f.Fail("moving", "required: the flag an axis shows while it moves (e.g. any(alpha_moving, beta_moving))");
}

void ReadErrors(const config::Section& s, CommandSet& c, const Prefixes& prefix) {
  if (s.Has("errors")) {
    const YAML::Node list = s.node()["errors"];
    if (!list.IsSequence()) s.Fail("errors", "expected a list of {reply, text, class, codes}");
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string key = "errors[" + std::to_string(i + 1) + "]";
      const config::Section e(s.file(), s.KeyPath(key), list[i]);
      if (!list[i].IsMap()) e.Fail("", "expected a mapping {reply, text, class, codes}");
      e.RejectUnknownKeys({"reply", "text", "class", "codes"});
      ErrorReply er;
      const std::string text = e.String("reply");
      CheckReplyText(e, "reply", text, c.reply_terminator);
      er.reply = Compile(e, "reply", text, prefix.reply, c.converters);
      er.text = e.String("text", er.text);
      er.error_class = ClassChoice(e, "class", ErrorClass::kRefused);
      er.codes = ErrorCodes(e, "codes");
      er.key = key;
      c.errors.push_back(std::move(er));
    }
  }
  if (!s.Has("error_queue")) return;
  const config::Section q = s.Child("error_queue");
  if (!q.node().IsMap()) s.Fail("error_queue", "expected {send, reply, empty, text, class, codes}");
  q.RejectUnknownKeys({"send", "reply", "empty", "text", "class", "codes", "max_reads"});
  ErrorQueue& eq = c.error_queue;
  eq.present = true;
  const std::string send = q.String("send"), reply = q.String("reply");
  CheckSendText(q, "send", prefix.send + send, c.send_terminator);
  CheckReplyText(q, "reply", reply, c.reply_terminator);
  eq.send = Compile(q, "send", send, prefix.send, c.converters);
  eq.reply = Compile(q, "reply", reply, prefix.reply, c.converters);
  eq.empty_code = q.Integer("empty", 0);
  eq.text = q.String("text", eq.text);
  eq.error_class = ClassChoice(q, "class", ErrorClass::kRefused);
  eq.codes = ErrorCodes(q, "codes");
  eq.max_reads = static_cast<int>(q.Integer("max_reads", eq.max_reads, 1, 256));
}

}  // namespace

CommandSet CommandSet::FromYaml(const config::Section& s) {
  s.RejectUnknownKeys({"kind",
                       "name",
                       "description",
                       "terminators",
                       "reply_timeout_ms",
                       "retries",
                       "max_reply_bytes",
                       "drain_ms",
                       "address",
                       "prefix",
                       "axes",
                       "converters",
                       "status_bits",
                       "bits",
                       "status_flags",
                       "fault_codes",
                       "operations",
                       "errors",
                       "error_queue",
                       "transient_retry"});
  CommandSet c;
  c.source = s.file();
  c.name = s.String("name");
  if (c.name.empty()) s.Fail("name", "must not be empty");
  (void)s.String("description", "");
  const config::Section term = s.Child("terminators");
  term.RejectUnknownKeys({"send", "reply"});
  c.send_terminator = term.String("send", c.send_terminator);
  c.reply_terminator = term.String("reply", c.reply_terminator);
  if (c.send_terminator.empty() || c.send_terminator.size() > 4)
    term.Fail("send", "must be 1..4 bytes, e.g. \"\\r\\n\"");
  if (c.reply_terminator.empty() || c.reply_terminator.size() > 4)
    term.Fail("reply", "must be 1..4 bytes, e.g. \"\\r\\n\"");
  c.reply_timeout_ms = static_cast<int>(s.Integer("reply_timeout_ms", c.reply_timeout_ms, 1, 60000));
  c.retries = static_cast<int>(s.Integer("retries", c.retries, 0, 10));
  c.max_reply_bytes = static_cast<size_t>(s.Integer("max_reply_bytes", 256, 8, 4096));
  c.drain_ms = static_cast<int>(s.Integer("drain_ms", c.drain_ms, 1, 10000));
  if (s.Has("address")) c.address = s.Integer("address", std::nullopt, 0, 99999999);
  const config::Section pre = s.Child("prefix");
  pre.RejectUnknownKeys({"send", "reply"});
  const Prefixes prefix{pre.String("send", ""), pre.String("reply", "")};
  const config::Section tr = s.Child("transient_retry");
  tr.RejectUnknownKeys({"attempts", "initial_ms", "max_ms"});
  c.transient.attempts = static_cast<int>(tr.Integer("attempts", c.transient.attempts, 1, 50));
  c.transient.initial_ms = static_cast<int>(tr.Integer("initial_ms", c.transient.initial_ms, 0, 60000));
  c.transient.max_ms = static_cast<int>(tr.Integer("max_ms", c.transient.max_ms, 0, 600000));
  if (c.transient.max_ms < c.transient.initial_ms)
    tr.Fail("max_ms", "must be >= initial_ms (" + std::to_string(c.transient.initial_ms) + ")");
  ReadAxes(s, c);

  const config::Section conv = s.Child("converters");
  if (conv.IsDefined())
    for (const auto& kv : conv.node()) {
      if (!kv.first.IsScalar()) conv.Fail("", "converter names must be plain names");
      const std::string name = kv.first.Scalar();
      if (name.empty() || name.find_first_of("{}:") != std::string::npos) conv.Fail(name, "a name without { } :");
      c.converters[name] = ValueConverter::FromYaml(conv.Child(name), name);
    }
  if (s.Has("status_bits")) c.status_bits = StatusBits::FromYaml(s.Child("status_bits"), c.status_bits);
  ReadStatusFlags(s, c);
  c.fault_codes = CodeTexts(s, "fault_codes");
  ReadOperations(s, c, prefix);
  ReadErrors(s, c, prefix);
  if (const CommandSetProblem p = CheckCommandSet(c); !p.what.empty()) s.Fail(p.key, p.what);
  return c;
}

CommandSet CommandSet::FromConfig(const config::Section& parent, const std::string& key) {
  if (!parent.Has(key)) parent.Fail(key, "required: the command set, a description file path or an inline mapping");
  if (parent.node()[key].IsMap()) return AtDescriptionKey(parent, key, [&] { return FromYaml(parent.Child(key)); });
  const config::Section file = LoadDescriptionFile(parent, key, parent.String(key), "turntable-command-set");
  return AtDescriptionKey(parent, key, [&] { return FromYaml(file); });
}

}  // namespace standcal::drivers
