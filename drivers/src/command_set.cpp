#include "standcal/drivers/command_set.hpp"

#include "standcal/config/section.hpp"
#include "standcal/drivers/description_file.hpp"

namespace standcal::drivers {

namespace {
constexpr const char* kOpNames[kCommandOps] = {"enable",        "disable",     "move",       "stop",
                                               "read_encoders", "read_status", "read_state", "fault_reset",
                                               "estop_reset",   "home"};

// A `{number: text}` mapping (fault codes, error codes).
std::map<long, std::string> CodeTexts(const config::Section& parent, const std::string& key) {
  std::map<long, std::string> out;
  if (!parent.Has(key)) return out;
  const config::Section s = parent.Child(key);
  for (const auto& kv : s.node()) {
    long code = 0;
    try {
      if (!kv.first.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      code = kv.first.as<long>();
    } catch (const YAML::Exception&) {
      s.Fail("", "keys must be integer codes, e.g. {1: following error}");
    }
    if (!kv.second.IsScalar()) s.Fail(kv.first.Scalar(), "expected the code's text");
    out[code] = kv.second.Scalar();
  }
  return out;
}

CommandTemplate Compile(const config::Section& s, const std::string& key, const std::string& prefix,
                        const std::map<std::string, ValueConverter>& converters) {
  const std::string text = s.String(key);
  CommandTemplate t;
  std::string error;
  if (!CommandTemplate::Compile(prefix + text, converters, t, &error))
    s.Fail(key, error + (prefix.empty() ? "" : " (with the prefix '" + prefix + "')"));
  if (t.empty()) s.Fail(key, "must not be empty (a reply with no bytes cannot be told from silence)");
  return t;
}
}  // namespace

const char* ToString(CommandOp op) { return kOpNames[static_cast<size_t>(op)]; }

bool CommandSet::UsesAddress() const {
  for (const auto& o : ops)
    if (o.present && (o.send.Uses(TemplateValue::kAddress) || o.reply.Uses(TemplateValue::kAddress))) return true;
  for (const auto& e : errors)
    if (e.reply.Uses(TemplateValue::kAddress)) return true;
  return false;
}

const ValueConverter* CommandSet::TargetConverter() const {
  return op(CommandOp::kMove).send.ConverterOf(TemplateValue::kAlpha);
}

bool CommandSet::StatusHasFlag(const std::string& flag) const {
  const CommandOperation& rs = op(CommandOp::kReadStatus);
  const ValueConverter* c = rs.reply.ConverterOf(TemplateValue::kStatus);
  if (c && c->kind == ValueConverter::Kind::kTokens) return c->tokens.count(flag) > 0;
  const StatusBits& b = status_bits;
  const int bit = flag == "enabled"       ? b.enabled
                  : flag == "moving"      ? b.moving
                  : flag == "in_position" ? b.in_position
                  : flag == "fault"       ? b.fault
                  : flag == "estop"       ? b.estop
                  : flag == "limit"       ? b.limit
                                          : b.homed;
  return bit >= 0;
}

std::string CommandSet::Validate() const {
  for (CommandOp o : {CommandOp::kMove, CommandOp::kStop, CommandOp::kReadStatus})
    if (!Has(o)) return std::string("operations.") + ToString(o) + " is required";
  if (!Has(CommandOp::kReadEncoders) && !Has(CommandOp::kReadState))
    return "operations.read_encoders (or read_state) is required";
  if (send_terminator.empty() || reply_terminator.empty()) return "terminators must not be empty";
  if (reply_timeout_ms < 1) return "reply_timeout_ms must be >= 1";
  for (size_t i = 0; i < kCommandOps; ++i) {
    const CommandOperation& o = ops[i];
    if (!o.present) continue;
    const std::string where = std::string("operations.") + kOpNames[i];
    const auto op = static_cast<CommandOp>(i);
    for (TemplateValue v : {TemplateValue::kStatus, TemplateValue::kFaultCode, TemplateValue::kCode,
                            TemplateValue::kText, TemplateValue::kIgnore})
      if (o.send.Uses(v)) return where + ".send: {" + ToString(v) + "} is read from replies, not sent";
    const bool move = op == CommandOp::kMove;
    for (TemplateValue v : {TemplateValue::kAlpha, TemplateValue::kBeta}) {
      if (move && !o.send.Uses(v)) return where + ".send must contain {" + std::string(ToString(v)) + "}: the target";
      if (!move && o.send.Uses(v)) return where + ".send: {" + std::string(ToString(v)) + "} belongs to move only";
    }
    for (TemplateValue v : {TemplateValue::kCode, TemplateValue::kText})
      if (o.reply.Uses(v)) return where + ".reply: {" + std::string(ToString(v)) + "} belongs to errors: replies";
    const bool reads_angles = op == CommandOp::kReadEncoders || op == CommandOp::kReadState;
    const bool reads_status = op == CommandOp::kReadStatus || op == CommandOp::kReadState;
    for (TemplateValue v : {TemplateValue::kAlpha, TemplateValue::kBeta}) {
      if (reads_angles && !o.reply.Uses(v))
        return where + ".reply must contain {" + std::string(ToString(v)) + "}: both encoders in one reply";
      if (!reads_angles && o.reply.Uses(v))
        return where + ".reply: {" + std::string(ToString(v)) + "} is not read here";
    }
    if (reads_status && !o.reply.Uses(TemplateValue::kStatus)) return where + ".reply must contain {status}";
    if (!reads_status && (o.reply.Uses(TemplateValue::kStatus) || o.reply.Uses(TemplateValue::kFaultCode)))
      return where + ".reply: the status is read by read_status / read_state only";
    for (TemplateValue v : {TemplateValue::kStatus, TemplateValue::kFaultCode, TemplateValue::kAddress}) {
      const ValueConverter* c = o.reply.ConverterOf(v);
      if (!c) c = o.send.ConverterOf(v);
      if (c && !(c->IntegerValued() || (v == TemplateValue::kStatus && c->kind == ValueConverter::Kind::kTokens)))
        return where + ": {" + ToString(v) + "} needs an integer or hex converter" +
               (v == TemplateValue::kStatus ? " (or tokens)" : "") + ", not " + c->Describe();
    }
    for (TemplateValue v : {TemplateValue::kAlpha, TemplateValue::kBeta}) {
      const ValueConverter* c = o.reply.ConverterOf(v);
      if (!c) c = o.send.ConverterOf(v);
      if (c && (!c->Numeric() || c->kind == ValueConverter::Kind::kTokens))
        return where + ": {" + std::string(ToString(v)) + "} needs a numeric converter, not " + c->Describe();
    }
  }
  // Targets are given in [0, 360] degrees (docs/protocols.md §1).
  for (TemplateValue v : {TemplateValue::kAlpha, TemplateValue::kBeta})
    if (auto p = op(CommandOp::kMove).send.ConverterOf(v)->RangeProblem(0, 360); !p.empty())
      return "operations.move.send {" + std::string(ToString(v)) + "}: " + p + " (targets are 0..360 degrees)";
  for (CommandOp o : {CommandOp::kReadStatus, CommandOp::kReadState}) {
    const ValueConverter* c = op(o).reply.ConverterOf(TemplateValue::kStatus);
    if (c && c->kind != ValueConverter::Kind::kTokens)
      if (auto e = status_bits.Validate(); !e.empty()) return "status_bits: " + e;
  }
  for (size_t i = 0; i < errors.size(); ++i) {
    const std::string where = "errors[" + std::to_string(i + 1) + "]";
    for (TemplateValue v :
         {TemplateValue::kAlpha, TemplateValue::kBeta, TemplateValue::kStatus, TemplateValue::kFaultCode})
      if (errors[i].reply.Uses(v))
        return where + ".reply: {" + std::string(ToString(v)) + "} is not read from an error";
  }
  return "";
}

std::string CommandSet::Describe() const {
  int n = 0;
  for (const auto& o : ops) n += o.present ? 1 : 0;
  return name + " (" + source + "): " + std::to_string(n) + " operations, " + std::to_string(errors.size()) +
         " error replies, reply timeout " + std::to_string(reply_timeout_ms) + " ms, " + std::to_string(retries) +
         " retries";
}

CommandSet CommandSet::FromYaml(const config::Section& s) {
  s.RejectUnknownKeys({"kind", "name", "description", "terminators", "reply_timeout_ms", "retries", "max_reply_bytes",
                       "drain_ms", "address", "prefix", "converters", "status_bits", "fault_codes", "operations",
                       "errors"});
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
  const config::Section prefix = s.Child("prefix");
  prefix.RejectUnknownKeys({"send", "reply"});
  const std::string send_prefix = prefix.String("send", ""), reply_prefix = prefix.String("reply", "");

  const config::Section conv = s.Child("converters");
  if (conv.IsDefined())
    for (const auto& kv : conv.node()) {
      if (!kv.first.IsScalar()) conv.Fail("", "converter names must be plain names");
      const std::string name = kv.first.Scalar();
      if (name.empty() || name.find_first_of("{}:") != std::string::npos) conv.Fail(name, "a name without { } :");
      c.converters[name] = ValueConverter::FromYaml(conv.Child(name), name);
    }
  if (s.Has("status_bits")) c.status_bits = StatusBits::FromYaml(s.Child("status_bits"), c.status_bits);
  c.fault_codes = CodeTexts(s, "fault_codes");

  const config::Section ops = s.Child("operations");
  if (!ops.IsDefined()) s.Fail("operations", "required: the controller's commands (move, stop, read_status, ...)");
  {
    std::vector<const char*> names(std::begin(kOpNames), std::end(kOpNames));
    for (const auto& kv : ops.node()) {
      if (!kv.first.IsScalar()) ops.Fail("", "operation names must be plain names");
      bool known = false;
      for (const char* n : names) known = known || kv.first.Scalar() == n;
      if (!known)
        ops.Fail(kv.first.Scalar(),
                 "unknown operation; allowed: enable, disable, move, stop, read_encoders, "
                 "read_status, read_state, fault_reset, estop_reset, home");
    }
  }
  for (size_t i = 0; i < kCommandOps; ++i) {
    if (!ops.Has(kOpNames[i])) continue;
    const config::Section o = ops.Child(kOpNames[i]);
    o.RejectUnknownKeys({"send", "reply"});
    if (!o.Has("reply"))
      o.Fail("reply",
             "required: what the controller answers (an acknowledgement at least: a command without one "
             "cannot be told from a lost one)");
    CommandOperation& op = c.ops[i];
    op.present = true;
    op.send = Compile(o, "send", send_prefix, c.converters);
    op.reply = Compile(o, "reply", reply_prefix, c.converters);
  }
  if (s.Has("errors")) {
    const YAML::Node list = s.node()["errors"];
    if (!list.IsSequence()) s.Fail("errors", "expected a list of {reply, text, codes}");
    for (size_t i = 0; i < list.size(); ++i) {
      const config::Section e(s.file(), s.KeyPath("errors[" + std::to_string(i + 1) + "]"), list[i]);
      if (!list[i].IsMap()) e.Fail("", "expected a mapping {reply, text, codes}");
      e.RejectUnknownKeys({"reply", "text", "codes"});
      ErrorReply er;
      er.reply = Compile(e, "reply", reply_prefix, c.converters);
      er.text = e.String("text", er.text);
      er.codes = CodeTexts(e, "codes");
      c.errors.push_back(std::move(er));
    }
  }
  if (auto v = c.Validate(); !v.empty()) s.Fail("", v);
  return c;
}

CommandSet CommandSet::FromConfig(const config::Section& parent, const std::string& key) {
  if (!parent.Has(key)) parent.Fail(key, "required: the command set, a description file path or an inline mapping");
  if (parent.node()[key].IsMap()) return AtDescriptionKey(parent, key, [&] { return FromYaml(parent.Child(key)); });
  const config::Section file = LoadDescriptionFile(parent, key, parent.String(key), "turntable-command-set");
  return AtDescriptionKey(parent, key, [&] { return FromYaml(file); });
}

}  // namespace standcal::drivers
