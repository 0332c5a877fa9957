// The command-set description's model and its checks (docs/protocols.md §5):
// what every operation must send and read, and what can never work. The
// YAML loader is command_set_loader.cpp.
#include "standcal/drivers/command_set.hpp"

#include <set>

#include "command_set_check.hpp"

namespace standcal::drivers {

namespace {
constexpr const char* kOpNames[kCommandOps] = {"enable",        "disable",     "move",       "stop",
                                               "read_encoders", "read_status", "read_state", "fault_reset",
                                               "estop_reset",   "home"};

std::string V(TemplateValue v) { return std::string("{") + ToString(v) + "}"; }

bool IsStatusOp(CommandOp op) { return op == CommandOp::kReadStatus || op == CommandOp::kReadState; }
bool IsAngleReadOp(CommandOp op) { return op == CommandOp::kReadEncoders || op == CommandOp::kReadState; }

}  // namespace

const char* ToString(CommandOp op) { return kOpNames[static_cast<size_t>(op)]; }

const char* ToString(ErrorClass c) {
  switch (c) {
    case ErrorClass::kTransient:
      return "transient";
    case ErrorClass::kRefused:
      return "refused";
    case ErrorClass::kFatal:
      return "fatal";
    case ErrorClass::kIgnore:
      return "ignore";
  }
  return "?";
}

std::string CommandExchange::Where() const { return axis < 0 ? key : key + (axis == 0 ? " (alpha)" : " (beta)"); }

bool CommandExchange::Reads(TemplateValue v) const { return ReadConverterOf(v) != nullptr; }

const ValueConverter* CommandExchange::ReadConverterOf(TemplateValue v) const {
  for (const CommandTemplate& t : reply)
    if (const ValueConverter* c = t.ConverterOf(v)) return c;
  return nullptr;
}

bool CommandOperation::Sends(TemplateValue v) const { return SendConverterOf(v) != nullptr; }
bool CommandOperation::Reads(TemplateValue v) const { return ReadConverterOf(v) != nullptr; }

const ValueConverter* CommandOperation::SendConverterOf(TemplateValue v) const {
  for (const CommandExchange& e : exchanges)
    if (const ValueConverter* c = e.send.ConverterOf(v)) return c;
  return nullptr;
}

const ValueConverter* CommandOperation::ReadConverterOf(TemplateValue v) const {
  for (const CommandExchange& e : exchanges)
    if (const ValueConverter* c = e.ReadConverterOf(v)) return c;
  return nullptr;
}

std::map<std::string, const ValueConverter*> CommandOperation::WordsRead() const {
  std::map<std::string, const ValueConverter*> out;
  for (const CommandExchange& e : exchanges)
    for (const CommandTemplate& t : e.reply)
      for (const auto& [w, c] : t.Words()) out.emplace(w, c);
  return out;
}

bool CommandOperation::AwaitsMotion() const {
  for (const CommandExchange& e : exchanges)
    if (e.await_motion) return true;
  return false;
}

ErrorClass ErrorReply::ClassOf(std::optional<long> code) const {
  if (code)
    if (const auto it = codes.find(*code); it != codes.end() && it->second.error_class) return *it->second.error_class;
  return error_class;
}

std::string ErrorReply::TextOf(std::optional<long> code) const {
  std::string t = text;
  if (code) {
    t += " code " + std::to_string(*code);
    if (const auto it = codes.find(*code); it != codes.end() && !it->second.text.empty())
      t += " (" + it->second.text + ")";
  }
  return t;
}

ErrorClass ErrorQueue::ClassOf(long code) const {
  if (const auto it = codes.find(code); it != codes.end() && it->second.error_class) return *it->second.error_class;
  return error_class;
}

std::string ErrorQueue::TextOf(long code) const {
  std::string t = text + " code " + std::to_string(code);
  if (const auto it = codes.find(code); it != codes.end() && !it->second.text.empty())
    t += " (" + it->second.text + ")";
  return t;
}

bool CommandSet::UsesAddress() const {
  auto uses = [](const CommandTemplate& t) { return t.Uses(TemplateValue::kAddress); };
  for (const auto& o : ops) {
    if (!o.present) continue;
    for (const auto& e : o.exchanges) {
      if (uses(e.send)) return true;
      for (const auto& r : e.reply)
        if (uses(r)) return true;
    }
  }
  for (const auto& e : errors)
    if (uses(e.reply)) return true;
  return error_queue.present && (uses(error_queue.send) || uses(error_queue.reply));
}

bool CommandSet::HasStatusFlags() const {
  for (const auto& f : status_flags)
    if (f) return true;
  return false;
}

const ValueConverter* CommandSet::TargetConverter() const {
  return op(CommandOp::kMove).SendConverterOf(TemplateValue::kAlpha);
}

bool CommandSet::StatusHasFlag(const std::string& flag) const {
  const auto& names = StatusFlagNames();
  size_t index = 0;
  while (index < names.size() && names[index] != flag) ++index;
  if (index == names.size()) return false;
  if (HasStatusFlags()) return status_flags[index].has_value();
  const ValueConverter* c = op(CommandOp::kReadStatus).ReadConverterOf(TemplateValue::kStatus);
  if (c && c->kind == ValueConverter::Kind::kTokens) return c->tokens.count(flag) > 0;
  const StatusBits& b = status_bits;
  const int bits[] = {b.enabled, b.moving, b.in_position, b.fault, b.estop, b.limit, b.homed};
  return bits[index] >= 0;
}

Status CommandSet::Validate() const {
  const CommandSetProblem p = CheckCommandSet(*this);
  if (p.what.empty()) return OkStatus();
  return InvalidArgument(p.key.empty() ? p.what : p.key + ": " + p.what);
}

CommandSetProblem CheckCommandSet(const CommandSet& c) {
  auto problem = [](std::string key, std::string what) { return CommandSetProblem{std::move(key), std::move(what)}; };
  for (CommandOp o : {CommandOp::kMove, CommandOp::kStop, CommandOp::kReadStatus})
    if (!c.Has(o))
      return problem("operations",
                     std::string(ToString(o)) + " is required (the run moves, stops and reads the status)");
  if (!c.Has(CommandOp::kReadEncoders) && !c.Has(CommandOp::kReadState))
    return problem("operations", "read_encoders (or read_state) is required: the run reads both encoders");
  if (c.send_terminator.empty() || c.reply_terminator.empty()) return problem("terminators", "must not be empty");
  if (c.reply_timeout_ms < 1) return problem("reply_timeout_ms", "must be >= 1");
  for (size_t i = 0; i < kCommandOps; ++i) {
    const CommandOperation& o = c.ops[i];
    if (!o.present) continue;
    const std::string where = std::string("operations.") + kOpNames[i];
    const auto op = static_cast<CommandOp>(i);
    if (o.exchanges.empty()) return problem(where, "has no exchange");
    const bool move = op == CommandOp::kMove;
    for (const CommandExchange& e : o.exchanges) {
      for (TemplateValue v : {TemplateValue::kStatus, TemplateValue::kFaultCode, TemplateValue::kCode,
                              TemplateValue::kText, TemplateValue::kIgnore})
        if (e.Sends(v)) return problem(e.key + ".send", V(v) + " is read from replies, not sent");
      for (TemplateValue v : {TemplateValue::kAlpha, TemplateValue::kBeta})
        if (!move && e.Sends(v)) return problem(e.key + ".send", V(v) + " (a target) belongs to move only");
      for (TemplateValue v : {TemplateValue::kCode, TemplateValue::kText})
        if (e.Reads(v)) return problem(e.key + ".reply", V(v) + " belongs to errors: replies");
      for (TemplateValue v : {TemplateValue::kAlpha, TemplateValue::kBeta})
        if (!IsAngleReadOp(op) && e.Reads(v))
          return problem(e.key + ".reply", V(v) + " is not read here (only read_encoders and read_state read angles)");
      if (!IsStatusOp(op) && (e.Reads(TemplateValue::kStatus) || e.Reads(TemplateValue::kFaultCode)))
        return problem(e.key + ".reply", "the status is read by read_status / read_state only");
      if (e.await_motion && op != CommandOp::kMove && op != CommandOp::kHome)
        return problem(e.key + ".await_motion", "only a move or home waits for the motion to end");
      if (e.check_errors && !c.error_queue.present)
        return problem(e.key + ".check_errors", "needs error_queue: {send, reply} (the query that reads an error)");
      // Converters: integers for words and codes, numbers for angles.
      for (TemplateValue v : {TemplateValue::kFaultCode, TemplateValue::kAddress}) {
        const ValueConverter* conv = e.ReadConverterOf(v);
        if (!conv) conv = e.send.ConverterOf(v);
        if (conv && !conv->IntegerValued())
          return problem(e.key, V(v) + " needs an integer or hex converter, not " + conv->Describe());
      }
      for (const CommandTemplate& t : e.reply)
        for (const auto& [w, conv] : t.Words())
          if (!(conv->IntegerValued() || conv->kind == ValueConverter::Kind::kTokens))
            return problem(e.key + ".reply", "{status" + (w == "status" ? "" : "." + w) +
                                                 "} needs an integer, hex or tokens converter, not " +
                                                 conv->Describe());
      for (TemplateValue v : {TemplateValue::kAlpha, TemplateValue::kBeta}) {
        const ValueConverter* conv = e.ReadConverterOf(v);
        if (!conv) conv = e.send.ConverterOf(v);
        if (conv && !conv->Numeric())
          return problem(e.key, V(v) + " needs a numeric converter, not " + conv->Describe());
        // Targets are given in [0, 360] degrees (docs/protocols.md §1).
        if (const ValueConverter* t = e.send.ConverterOf(v))
          if (auto p = t->RangeProblem(0, 360); !p.empty())
            return problem(e.key + ".send", V(v) + ": " + p + " (targets are 0..360 degrees)");
      }
    }
    if (move)
      for (TemplateValue v : {TemplateValue::kAlpha, TemplateValue::kBeta})
        if (!o.Sends(v)) return problem(where, "must send " + V(v) + ": the target (in one exchange or each_axis)");
    if (IsAngleReadOp(op))
      for (TemplateValue v : {TemplateValue::kAlpha, TemplateValue::kBeta})
        if (!o.Reads(v))
          return problem(where, "must read " + V(v) + ": both encoders (one reply, several lines or each_axis)");
    if (IsStatusOp(op)) {
      const auto words = o.WordsRead();
      if (c.HasStatusFlags()) {
        // Every word a flag looks at must be read by this operation's replies.
        for (size_t f = 0; f < kStatusFlags; ++f) {
          if (!c.status_flags[f]) continue;
          std::set<std::string> need;
          c.status_flags[f]->Words(need);
          for (const std::string& w : need) {
            const auto it = words.find(w);
            if (it == words.end())
              return problem("status_flags." + StatusFlagNames()[f],
                             "uses the word '" + w + "', which no reply of " + where + " reads (" +
                                 (w == "status" ? "{status}" : "{status." + w + "}") + ")");
          }
        }
      } else {
        const ValueConverter* conv = o.ReadConverterOf(TemplateValue::kStatus);
        if (!conv || !words.count("status"))
          return problem(where, "must read {status} (or the words of status_flags:)");
        if (conv->kind != ValueConverter::Kind::kTokens) {
          if (Status e = c.status_bits.Validate(); !e) return problem("status_bits", e.error().message);
        } else if (!conv->tokens.count("moving")) {
          return problem("converters." + conv->name + ".tokens.moving",
                         "required: the token the controller shows while an axis moves");
        }
      }
    }
  }
  if (c.HasStatusFlags()) {
    if (!c.status_flags[1]) return problem("status_flags.moving", "is required: the flag an axis shows while it moves");
    if (c.status_flags[0] && !c.Has(CommandOp::kEnable))
      return problem("status_flags.enabled",
                     "is read but there is no operations.enable: the run could never enable the axes "
                     "(drop the flag for a controller that is always enabled)");
  }
  for (size_t i = 0; i < c.errors.size(); ++i) {
    const ErrorReply& e = c.errors[i];
    for (TemplateValue v :
         {TemplateValue::kAlpha, TemplateValue::kBeta, TemplateValue::kStatus, TemplateValue::kFaultCode})
      if (e.reply.Uses(v)) return problem(e.key + ".reply", V(v) + " is not read from an error");
  }
  if (c.error_queue.present) {
    if (!c.error_queue.reply.Uses(TemplateValue::kCode))
      return problem("error_queue.reply", "must contain {code}: how the query's answer says which error (or none)");
    for (TemplateValue v :
         {TemplateValue::kAlpha, TemplateValue::kBeta, TemplateValue::kStatus, TemplateValue::kFaultCode})
      if (c.error_queue.reply.Uses(v)) return problem("error_queue.reply", V(v) + " is not read from an error");
  }
  return {};
}

std::string CommandSet::Describe() const {
  int n = 0, exchanges = 0;
  for (const auto& o : ops) {
    n += o.present ? 1 : 0;
    exchanges += static_cast<int>(o.exchanges.size());
  }
  return name + " (" + source + "): " + std::to_string(n) + " operations (" + std::to_string(exchanges) +
         " exchanges), " + std::to_string(errors.size()) + " error replies" +
         (error_queue.present ? ", an error queue" : "") + ", reply timeout " + std::to_string(reply_timeout_ms) +
         " ms, " + std::to_string(retries) + " retries";
}

}  // namespace standcal::drivers
