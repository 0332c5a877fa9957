// How the simulated controller answers one request line of a command-set
// description (CommandServer::Handle, docs/simulator.md "Command-set
// stands"): the description read the other way round. The wire loop is
// command_server.cpp.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "standcal/sim/command_server.hpp"
#include "standcal/sim/stand.hpp"

namespace standcal::sim {

using drivers::CommandExchange;
using drivers::CommandOp;
using drivers::ErrorClass;
using drivers::TemplateValue;
using drivers::TemplateValues;

namespace {

uint16_t CommandOf(CommandOp op) {
  switch (op) {
    case CommandOp::kEnable:
      return commands::kEnable;
    case CommandOp::kDisable:
      return commands::kDisable;
    case CommandOp::kStop:
      return commands::kStop;
    case CommandOp::kFaultReset:
      return commands::kFaultReset;
    case CommandOp::kEstopReset:
      return commands::kEstopReset;
    case CommandOp::kHome:
      return commands::kHome;
    default:
      return commands::kNone;
  }
}
// The simulator's status word has the flags at the default bit numbers;
// a description may put them elsewhere.
uint16_t Remap(uint16_t word, const drivers::StatusBits& to) {
  const int bits[] = {to.enabled, to.moving, to.in_position, to.fault, to.estop, to.limit, to.homed};
  uint16_t out = 0;
  for (int k = 0; k < 7; ++k)
    if (((word >> k) & 1) && bits[k] >= 0) out = static_cast<uint16_t>(out | (1u << bits[k]));
  return out;
}
bool IsRead(CommandOp op) {
  return op == CommandOp::kReadEncoders || op == CommandOp::kReadStatus || op == CommandOp::kReadState;
}
double Wrap360(double deg) {
  double d = std::fmod(deg, 360.0);
  return d < 0 ? d + 360.0 : d;
}
// A code of class `cls` among `codes` (whose unlisted codes have class
// `def`): the first listed with that class explicitly, else `fallback` when
// its class is `cls`, else the first listed without a class of its own.
std::optional<long> CodeOfClass(const std::map<long, drivers::ErrorCodeInfo>& codes, ErrorClass def, ErrorClass cls,
                                long fallback) {
  for (const auto& [code, info] : codes)
    if (info.error_class && *info.error_class == cls) return code;
  const auto it = codes.find(fallback);
  const ErrorClass fallback_class = it == codes.end() ? def : it->second.error_class.value_or(def);
  if (fallback_class == cls) return fallback;
  for (const auto& [code, info] : codes)
    if (!info.error_class && def == cls) return code;
  return std::nullopt;
}

}  // namespace

CommandServer::CommandServer(const CommandServerOptions& options, CommandPort& port)
    : o_(options), port_(port), address_(options.Address()) {
  const drivers::CommandSet& set = o_.set;
  // Unterminated commands (a single character) are recognised as bytes.
  TemplateValues addr;
  if (address_ >= 0) addr.Set(TemplateValue::kAddress, static_cast<double>(address_));
  for (const auto& op : set.ops)
    for (const auto& e : op.exchanges)
      if (!e.terminate)
        if (auto r = e.send.Format(addr); r.ok() && !r->empty()) raw_commands_.push_back(*r);
  // Which exchange of a move starts the motion: the first after the last
  // one that carries a target (":MOVE" after ":POS:A", ":POS:B"), except an
  // operation-complete wait; without one each target command starts its
  // axis ("MA 1 90", "MA 2 45").
  const auto& mv = set.op(CommandOp::kMove).exchanges;
  move_targets_.assign(mv.size(), false);
  move_starts_.assign(mv.size(), false);
  long last_target = -1;
  for (size_t k = 0; k < mv.size(); ++k)
    if (mv[k].Sends(TemplateValue::kAlpha) || mv[k].Sends(TemplateValue::kBeta)) {
      move_targets_[k] = true;
      last_target = static_cast<long>(k);
    }
  bool started = false;
  for (size_t k = static_cast<size_t>(last_target + 1); k < mv.size() && !started; ++k)
    if (!mv[k].await_motion) move_starts_[k] = started = true;
  if (!started) move_starts_ = move_targets_;
}

std::optional<CommandServer::Match> CommandServer::Find(const std::string& line) const {
  // One command may serve several operations (a Zaber "get pos" answers
  // with the position and the status): the exchange whose reply carries
  // the most values is the one answered, so every reader finds its values.
  std::optional<Match> best;
  size_t best_values = 0;
  for (size_t i = 0; i < drivers::kCommandOps; ++i) {
    const auto& op = o_.set.ops[i];
    if (!op.present) continue;
    for (size_t k = 0; k < op.exchanges.size(); ++k) {
      TemplateValues v;
      if (!op.exchanges[k].send.Match(line, v, nullptr)) continue;
      size_t values = 0;
      for (const auto& r : op.exchanges[k].reply) {
        values += r.Words().size();
        for (TemplateValue t : {TemplateValue::kAlpha, TemplateValue::kBeta, TemplateValue::kFaultCode})
          values += r.Uses(t) ? 1 : 0;
      }
      if (!best || values > best_values) {
        best = Match{static_cast<CommandOp>(i), k, v};
        best_values = values;
      }
    }
  }
  return best;
}

std::string CommandServer::Error(ErrorClass cls, long fallback_code, const std::string& text, bool silent,
                                 bool* replied) {
  const drivers::CommandSet& set = o_.set;
  *replied = false;
  TemplateValues v;
  if (address_ >= 0) v.Set(TemplateValue::kAddress, static_cast<double>(address_));
  v.text = text;
  if (!silent && !set.errors.empty()) {
    // The first error reply that can say an error of this class, else the
    // first that is not transient (an error must not pass by asking again).
    const drivers::ErrorReply* use = &set.errors.front();
    for (const auto& e : set.errors)
      if (e.error_class != ErrorClass::kTransient) {
        use = &e;
        break;
      }
    long code = fallback_code;
    for (const auto& e : set.errors) {
      if (!e.reply.Uses(TemplateValue::kCode)) {
        if (e.error_class != cls) continue;
        use = &e;
        break;
      }
      if (auto c = CodeOfClass(e.codes, e.error_class, cls, fallback_code)) {
        use = &e;
        code = *c;
        break;
      }
    }
    v.Set(TemplateValue::kCode, static_cast<double>(code));
    auto r = use->reply.Format(v);
    if (!r.ok()) return "";
    *replied = true;
    ++stats_.error_replies;
    return *r;
  }
  if (set.error_queue.present) {
    const auto& q = set.error_queue;
    const long code = CodeOfClass(q.codes, q.error_class, cls, fallback_code).value_or(fallback_code);
    if (error_queue_.size() < 64) error_queue_.push_back({code, text});
    ++stats_.queued_errors;
  }
  return "";
}

TemplateValues CommandServer::ReadValues(CommandOp op) {
  const drivers::CommandSet& set = o_.set;
  TemplateValues out;
  if (address_ >= 0) out.Set(TemplateValue::kAddress, static_cast<double>(address_));
  const auto [al, be] = port_.Encoders();
  const auto [word, fault] = port_.Status();
  out.Set(TemplateValue::kAlpha, al);
  out.Set(TemplateValue::kBeta, be);
  out.Set(TemplateValue::kFaultCode, fault);
  if (set.HasStatusFlags()) {
    // Each word the replies read, written so every flag expression shows
    // the stand's state: per axis where its bits belong to an axis.
    std::map<std::string, double> words;
    for (const auto& [w, c] : set.op(op).WordsRead()) words[w] = 0;
    const auto axes = port_.Axes();
    for (size_t k = 0; k < drivers::kStatusFlags; ++k) {
      if (!set.status_flags[k]) continue;
      const bool global = ((word >> k) & 1) != 0;
      std::array<bool, 2> per_axis{global, global};
      if (k == 1) per_axis = {axes[0].moving, axes[1].moving};
      if (k == 2) per_axis = {axes[0].in_position, axes[1].in_position};
      set.status_flags[k]->Assign(global, per_axis, words);
    }
    out.words = words;
    if (const auto it = words.find("status"); it != words.end()) out.Set(TemplateValue::kStatus, it->second);
    return out;
  }
  const drivers::ValueConverter* sc = set.op(op).ReadConverterOf(TemplateValue::kStatus);
  const bool tokens = sc && sc->kind == drivers::ValueConverter::Kind::kTokens;
  const double w = tokens ? word : Remap(word, set.status_bits);
  out.Set(TemplateValue::kStatus, w);
  out.words["status"] = w;
  return out;
}

std::string CommandServer::FormatReply(const CommandExchange& e, const TemplateValues& in) {
  std::string bytes;
  for (const auto& line : e.reply) {
    TemplateValues v = in;
    auto r = line.Format(v);
    if (!r.ok() && v.Has(TemplateValue::kAlpha)) {
      // An encoder a little below 0 (an overshoot) on an unsigned converter
      // reads as the same attitude just under 360.
      v.Set(TemplateValue::kAlpha, Wrap360(v.Get(TemplateValue::kAlpha)));
      v.Set(TemplateValue::kBeta, Wrap360(v.Get(TemplateValue::kBeta)));
      r = line.Format(v);
    }
    if (!r.ok()) {
      spdlog::warn("standsim: command set {}: cannot format the reply of {}: {}", o_.set.name, e.Where(),
                   r.error().message);
      return "";
    }
    bytes += *r + o_.set.reply_terminator;
  }
  return bytes;
}

bool CommandServer::AtRest() {
  const auto [word, fault] = port_.Status();
  (void)fault;
  return (word & status_bits::kMoving) == 0;
}

CommandServer::Answer CommandServer::Handle(const std::string& line) {
  Answer a;
  const drivers::CommandSet& set = o_.set;
  std::lock_guard lock(stats_mutex_);
  ++stats_.requests;
  const auto& q = set.error_queue;
  TemplateValues qv;
  const bool queue_query = q.present && q.send.Match(line, qv, nullptr);
  const std::optional<Match> m = queue_query ? std::nullopt : Find(line);
  // A request for another station on a multi-drop line is not ours to answer.
  for (const TemplateValues* v : {static_cast<const TemplateValues*>(&qv), m ? &m->values : nullptr})
    if (v && v->Has(TemplateValue::kAddress) && v->Get(TemplateValue::kAddress) != static_cast<double>(address_))
      return a;
  const CommandPort::Faults f = port_.NextRequest();
  if (f.drop) {
    ++stats_.dropped;
    return a;
  }
  const CommandExchange* e = m ? &set.op(m->op).exchanges[m->exchange] : nullptr;
  const bool silent = e && e->silent;
  std::string reply;
  bool replied = false;
  if (queue_query) {
    TemplateValues v;
    if (address_ >= 0) v.Set(TemplateValue::kAddress, static_cast<double>(address_));
    v.Set(TemplateValue::kCode, static_cast<double>(q.empty_code));
    v.text = "No error";
    if (!error_queue_.empty()) {
      v.Set(TemplateValue::kCode, static_cast<double>(error_queue_.front().code));
      v.text = error_queue_.front().text;
      error_queue_.pop_front();
    }
    auto r = q.reply.Format(v);
    if (r.ok()) reply = *r + set.reply_terminator;
    replied = r.ok();
    ++stats_.replies;
  } else if (!m) {
    ++stats_.unknown_requests;
    reply = Error(ErrorClass::kRefused, 1, "unknown command", set.errors.empty(), &replied);
    if (replied) reply += set.reply_terminator;
  } else if (f.fatal || f.refuse) {
    // Not carried out: the controller's error instead (in its queue for a
    // description without inline errors; a query is answered all the same).
    reply = f.fatal ? Error(ErrorClass::kFatal, 9, "fatal (simulator knob fatal_replies)", silent, &replied)
                    : Error(ErrorClass::kTransient, 2, "busy (simulator knob exception_replies)", silent, &replied);
    if (replied) {
      reply += set.reply_terminator;
    } else if (!silent) {
      TemplateValues none;
      if (address_ >= 0) none.Set(TemplateValue::kAddress, static_cast<double>(address_));
      reply = FormatReply(*e, IsRead(m->op) ? ReadValues(m->op) : none);
      replied = !reply.empty();
    }
  } else {
    std::string rejected;
    TemplateValues out;
    if (address_ >= 0) out.Set(TemplateValue::kAddress, static_cast<double>(address_));
    switch (m->op) {
      case CommandOp::kMove: {
        for (auto [v, i] : {std::pair{TemplateValue::kAlpha, 0}, std::pair{TemplateValue::kBeta, 1}}) {
          if (!m->values.Has(v)) continue;
          double deg = m->values.Get(v);
          const drivers::ValueConverter* c = e->send.ConverterOf(v);
          // A scaled-binary angle is modulo 360: the stand is given [0, 360).
          if (c && c->Wraps()) deg = Wrap360(deg);
          pending_[static_cast<size_t>(i)] = deg;
        }
        if (move_starts_[m->exchange]) {
          // A controller without an enable command is always enabled.
          if (!set.Has(CommandOp::kEnable)) (void)port_.Command(commands::kEnable);
          // An axis no command of this move named keeps the target the stand
          // holds (not an encoder reading with its noise).
          const auto [al, be] = port_.Targets();
          const double a = pending_[0].value_or(al), b = pending_[1].value_or(be);
          pending_ = {};
          if (port_.RefuseMove())
            rejected = "move refused (simulator knob refuse_moves)";
          else
            rejected = port_.Move(a, b);
        }
        break;
      }
      case CommandOp::kReadEncoders:
      case CommandOp::kReadStatus:
      case CommandOp::kReadState:
        out = ReadValues(m->op);
        break;
      default:
        if (!e->await_motion) rejected = port_.Command(CommandOf(m->op));
        break;
    }
    if (!rejected.empty()) {
      reply = Error(ErrorClass::kRefused, 3, rejected, silent, &replied);
      if (replied) reply += set.reply_terminator;
      // A description without inline errors answers as if nothing happened;
      // the error is in its queue.
      if (!replied && !silent) {
        reply = FormatReply(*e, out);
        replied = !reply.empty();
      }
    } else if (!silent) {
      reply = FormatReply(*e, out);
      replied = !reply.empty();
      if (replied) ++stats_.replies;
      a.after_motion = e->await_motion;
    }
  }
  if (!replied) return a;
  if (f.garble && !reply.empty()) {
    const size_t first = std::min(reply.size(), reply.find(set.reply_terminator));  // inside the first line
    reply[first / 2] = static_cast<char>(0xFF);
    ++stats_.garbled;
  }
  a.reply = true;
  a.bytes = reply;
  a.delay_ms = f.delay_ms;
  return a;
}

}  // namespace standcal::sim
