#include "command_axis_controller.hpp"

#include <algorithm>
#include <cmath>
#include <thread>

#include "standcal/drivers/reconnect_backoff.hpp"
#include "standcal/drivers/tcp_transport.hpp"

namespace standcal::drivers {

using Clock = std::chrono::steady_clock;

namespace {
std::unique_ptr<ByteTransport> LinkTransport(const TurntableOptions& o) {
  const CommandOptions& c = o.command;
  if (c.transport == CommandOptions::Transport::kTcp)
    return std::make_unique<TcpTransport>(c.host, c.port,
                                          std::chrono::milliseconds(std::max(1000, 2 * c.set.reply_timeout_ms)));
  return MakeTransport(c.serial_transport, c.serial);
}
CommandOp OpOf(MotionCommand c) {
  switch (c) {
    case MotionCommand::kEnable:
      return CommandOp::kEnable;
    case MotionCommand::kDisable:
      return CommandOp::kDisable;
    case MotionCommand::kStop:
      return CommandOp::kStop;
    case MotionCommand::kEstopReset:
      return CommandOp::kEstopReset;
    case MotionCommand::kFaultReset:
      return CommandOp::kFaultReset;
    case MotionCommand::kHome:
      return CommandOp::kHome;
  }
  return CommandOp::kStop;
}
bool IsRead(CommandOp op) {
  return op == CommandOp::kReadEncoders || op == CommandOp::kReadStatus || op == CommandOp::kReadState;
}
void Merge(TemplateValues& into, const TemplateValues& from) {
  for (size_t i = 0; i < kTemplateValues; ++i)
    if (from.has[i]) {
      into.has[i] = true;
      into.number[i] = from.number[i];
    }
  if (!from.text.empty()) into.text = from.text;
  for (const auto& [w, v] : from.words) into.words[w] = v;
}
// "read_status ('@8STA')" for an operation of one exchange, else
// "move (operations.move[2] (beta): ':POS2:ANGL +3.0E+01')".
std::string Naming(const CommandSet& set, CommandOp op, const CommandExchange& e, const std::string& request) {
  const bool one = set.op(op).exchanges.size() == 1;
  return std::string(ToString(op)) + " (" + (one ? "" : e.Where() + ": ") + "'" + ShowBytes(request) + "')";
}
std::string Template(const CommandExchange& e, size_t line) {
  return line < e.reply.size() ? ShowBytes(e.reply[line].text()) : std::string();
}
}  // namespace

CommandAxisController::CommandAxisController(const TurntableOptions& options, std::unique_ptr<ByteTransport> transport)
    : o_(options),
      set_(o_.command.set),
      address_(o_.command.Address()),
      describe_(o_.command.Describe()),
      link_(transport ? std::move(transport) : LinkTransport(o_), set_.send_terminator, set_.reply_terminator,
            set_.max_reply_bytes) {}

void CommandAxisController::SetAbortCheck(std::function<bool()> should_abort) {
  std::lock_guard lock(io_mutex_);
  should_abort_ = std::move(should_abort);
}

bool CommandAxisController::IsConnected() const {
  std::lock_guard lock(io_mutex_);
  return link_.IsOpen();
}

void CommandAxisController::Disconnect() {
  std::lock_guard lock(io_mutex_);
  link_.Close();
}

uint64_t CommandAxisController::StaleBytes() const {
  std::lock_guard lock(io_mutex_);
  return link_.stale_bytes();
}

std::string CommandAxisController::FaultCodeText(uint16_t code) const {
  const auto it = set_.fault_codes.find(code);
  if (it != set_.fault_codes.end()) return it->second;
  return code == 0 ? "none" : "unknown fault code";
}

Status CommandAxisController::EnsureConnected() {
  if (link_.IsOpen()) return OkStatus();
  if (Status v = o_.command.Validate(); !v) return v.error();
  Status s = ConnectWithBackoff(
      o_.reconnect, [this] { return link_.Open(); }, should_abort_, describe_);
  if (!s.ok()) {
    Error e = s.error();
    if (e.code != Error::Code::kCancelled) {
      e.message = describe_ + ": cannot connect: " + e.message;
      stats_.Failed(e);
    }
    return e;
  }
  if (ever_connected_) stats_.Reconnected();
  ever_connected_ = true;
  return s;
}

Status CommandAxisController::Connect() {
  std::lock_guard lock(io_mutex_);
  link_.Close();
  if (auto s = EnsureConnected(); !s.ok()) return s;
  // Errors queued before this session are not its own: read them out (and,
  // on a wrong description, find out now rather than mid-run). Not on the
  // automatic reconnects: a stop after a cut-short wait must not depend on
  // a query being answered.
  if (set_.error_queue.present) {
    Outcome q = ReadErrorQueue("connect");
    if (q.error) return *q.error;
  }
  return OkStatus();
}

void CommandAxisController::Recover() {
  if (o_.command.transport == CommandOptions::Transport::kTcp)
    link_.Close();  // reconnected on the next request: a late reply dies with the old connection
  else
    link_.Drain(std::chrono::milliseconds(set_.drain_ms), std::chrono::milliseconds(set_.reply_timeout_ms));
}

bool CommandAxisController::AddressOk(const TemplateValues& v, std::string* why) const {
  if (!v.Has(TemplateValue::kAddress) || v.Get(TemplateValue::kAddress) == static_cast<double>(address_)) return true;
  if (why)
    *why = "reply from address " + std::to_string(static_cast<long>(v.Get(TemplateValue::kAddress))) + ", expected " +
           std::to_string(address_);
  return false;
}

std::optional<CommandAxisController::ControllerError> CommandAxisController::MatchError(const std::string& line) const {
  for (const ErrorReply& e : set_.errors) {
    TemplateValues ev;
    if (!e.reply.Match(line, ev, nullptr) || !AddressOk(ev, nullptr)) continue;
    std::optional<long> code;
    if (ev.Has(TemplateValue::kCode)) code = static_cast<long>(ev.Get(TemplateValue::kCode));
    ControllerError c;
    c.error_class = e.ClassOf(code);
    c.text = e.TextOf(code) + (ev.text.empty() ? "" : ": " + ev.text);
    c.reply = ShowBytes(line);
    return c;
  }
  return std::nullopt;
}

CommandAxisController::Outcome CommandAxisController::ReadErrorQueue(const std::string& context) {
  const ErrorQueue& q = set_.error_queue;
  Outcome out;
  TemplateValues v;
  if (address_ >= 0) v.Set(TemplateValue::kAddress, static_cast<double>(address_));
  auto request = q.send.Format(v);
  if (!request.ok()) {
    out.error = MakeError(Error::Code::kInvalidArgument, describe_ + ": error_queue.send: " + request.error().message);
    return out;
  }
  const auto timeout = std::chrono::milliseconds(set_.reply_timeout_ms);
  for (int i = 0; i < q.max_reads; ++i) {
    const auto start = Clock::now();
    Status sent = link_.Send(*request, true, timeout);
    Result<std::string> line =
        sent.ok() ? link_.ReadLine(*request, Clock::now() + timeout, timeout, {}) : Result<std::string>(sent.error());
    if (!line.ok()) {
      Error e = line.error();
      e.message = describe_ + ": reading the error queue after " + context + ": " + e.message;
      stats_.Failed(e);
      Recover();
      out.error = e;
      return out;
    }
    TemplateValues got;
    std::string why;
    if (!q.reply.Match(*line, got, &why) || !AddressOk(got, &why)) {
      Error e = MakeError(Error::Code::kProtocol,
                          describe_ + ": the reply to the error query '" + ShowBytes(*request) + "' after " + context +
                              " does not match the description " + set_.source + " (error_queue.reply '" +
                              ShowBytes(q.reply.text()) + "'): got '" + ShowBytes(*line) + "' (" + why + ")");
      stats_.Failed(e);
      Recover();
      out.error = e;
      return out;
    }
    stats_.Ok(false, start);
    const long code = static_cast<long>(got.Get(TemplateValue::kCode));
    if (code == q.empty_code) return out;
    const ErrorClass cls = q.ClassOf(code);
    if (cls == ErrorClass::kIgnore || out.refused) continue;  // the first error counts; the rest are read out
    ControllerError c;
    c.error_class = cls;
    c.text = q.TextOf(code) + (got.text.empty() ? "" : ": " + got.text);
    c.reply = ShowBytes(*line);
    out.refused = c;
  }
  return out;
}

CommandAxisController::Outcome CommandAxisController::Exchange(CommandOp op, const CommandExchange& e,
                                                               const std::string& request, uint64_t epoch) {
  Outcome out;
  const std::string where = Naming(set_, op, e, request);
  const int attempts = e.silent ? 1 : set_.retries + 1;  // a command without a reply is never re-sent blindly
  const auto timeout = std::chrono::milliseconds(e.timeout_ms > 0 ? e.timeout_ms : set_.reply_timeout_ms);
  // Only an operation-complete wait (seconds, a whole move) may be cut short.
  std::function<bool()> interrupted;
  if (e.await_motion)
    interrupted = [this, epoch] { return interrupts_.load() != epoch || (should_abort_ && should_abort_()); };
  Error last;
  for (int attempt = 1; attempt <= attempts; ++attempt) {
    if (auto s = EnsureConnected(); !s.ok()) {
      out.error = s.error();
      return out;
    }
    const auto start = Clock::now();
    if (auto s = link_.Send(request, e.terminate, timeout); !s.ok()) {
      last = s.error();
      last.message = describe_ + ": " + where + ": " + last.message;
      stats_.Failed(last);
      Recover();
      if (e.silent) break;
      continue;
    }
    TemplateValues got;
    bool retry = false;
    const auto deadline = Clock::now() + timeout;
    for (size_t k = 0; k < e.reply.size() && !retry; ++k) {
      auto line = link_.ReadLine(request, deadline, timeout, interrupted);
      if (!line.ok()) {
        last = line.error();
        last.message = describe_ + ": " + where + ": " + last.message;
        Recover();
        if (last.code == Error::Code::kCancelled) {
          out.error = last;
          return out;
        }
        stats_.Failed(last);
        retry = true;
        break;
      }
      TemplateValues v;
      std::string why;
      if (e.reply[k].Match(*line, v, &why) && AddressOk(v, &why)) {
        Merge(got, v);
        continue;
      }
      if (auto c = MatchError(*line)) {
        out.refused = c;
        return out;
      }
      // Neither the description's reply nor an error: the bytes are what
      // people need to see (and the file that says what was expected).
      last = MakeError(
          Error::Code::kProtocol,
          describe_ + ": the reply to " + where + " does not match the description " + set_.source + ": got '" +
              ShowBytes(*line) + "'" +
              (e.reply.size() > 1 ? " as line " + std::to_string(k + 1) + " of " + std::to_string(e.reply.size())
                                  : "") +
              ", expected '" + Template(e, k) + "' (" + why + ")");
      stats_.Failed(last);
      Recover();
      retry = true;
    }
    if (retry) continue;
    stats_.Ok(!IsRead(op), start);
    if (e.check_errors) {
      Outcome q = ReadErrorQueue(where);
      if (q.error || q.refused) return q;
    }
    out.values = got;
    return out;
  }
  if (attempts > 1) last.message += " (" + std::to_string(attempts) + " attempts)";
  out.error = last;
  return out;
}

Result<TemplateValues> CommandAxisController::Request(CommandOp op, TemplateValues values) {
  const CommandOperation& o = set_.op(op);
  const std::string name = ToString(op);
  if (!o.present)
    return MakeError(Error::Code::kInvalidArgument,
                     describe_ + ": the command set " + set_.name + " has no " + name + " operation");
  if (address_ >= 0) values.Set(TemplateValue::kAddress, static_cast<double>(address_));
  // A Stop() from another thread after this operation began cuts its
  // operation-complete wait short.
  const uint64_t epoch = interrupts_.load();
  std::lock_guard lock(io_mutex_);
  TemplateValues all;
  for (const CommandExchange& e : o.exchanges) {
    auto request = e.send.Format(values);
    if (!request.ok())
      return MakeError(Error::Code::kInvalidArgument,
                       describe_ + ": " + name + " (" + e.Where() + "): " + request.error().message);
    // A transient error is asked again after a back-off; anything else ends the operation.
    int delay_ms = set_.transient.initial_ms;
    const auto t0 = Clock::now();
    for (int attempt = 1;; ++attempt) {
      Outcome r = Exchange(op, e, *request, epoch);
      if (r.error) return *r.error;
      if (!r.refused) {
        Merge(all, r.values);
        break;
      }
      const ControllerError& c = *r.refused;
      const std::string what =
          describe_ + (c.error_class == ErrorClass::kFatal ? ": fatal controller error in " : ": controller refused ") +
          Naming(set_, op, e, *request) + ": " + c.text + "; reply '" + c.reply + "'";
      if (c.error_class == ErrorClass::kIgnore) break;
      if (c.error_class == ErrorClass::kTransient && attempt < set_.transient.attempts) {
        std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
        delay_ms = std::min(set_.transient.max_ms, std::max(1, delay_ms * 2));
        continue;
      }
      Error err;
      if (c.error_class == ErrorClass::kTransient) {
        const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0).count();
        err = MakeError(Error::Code::kBusy, what + "; class transient, still after " + std::to_string(attempt) +
                                                " attempts in " + std::to_string(ms) + " ms (transient_retry)");
      } else {
        err = MakeError(c.error_class == ErrorClass::kFatal ? Error::Code::kFatal : Error::Code::kRefused,
                        what + "; class " + ToString(c.error_class));
      }
      stats_.Failed(err);
      return err;
    }
  }
  return all;
}

Status CommandAxisController::Command(MotionCommand command) {
  const CommandOp op = OpOf(command);
  if (!set_.Has(op)) {
    if (command == MotionCommand::kEnable) return OkStatus();  // a controller that is always enabled
    return MakeError(Error::Code::kInvalidArgument, "command " + std::string(ToString(command)) + ": the command set " +
                                                        set_.name + " has no " + ToString(op) + " operation");
  }
  auto r = Request(op, {});
  if (!r.ok()) return MakeError(r.error().code, "command " + std::string(ToString(command)) + ": " + r.error().message);
  return OkStatus();
}

Status CommandAxisController::CheckTarget(AnglePair target) const {
  for (const CommandExchange& e : set_.op(CommandOp::kMove).exchanges)
    for (auto [v, deg, which] : {std::tuple{TemplateValue::kAlpha, target.alpha_deg, "alpha"},
                                 std::tuple{TemplateValue::kBeta, target.beta_deg, "beta"}}) {
      const ValueConverter* c = e.send.ConverterOf(v);
      if (!c) continue;
      if (auto r = c->Format(deg); !r.ok())
        return MakeError(Error::Code::kInvalidArgument, std::string(which) + " target: " + r.error().message);
    }
  return OkStatus();
}

Status CommandAxisController::StartMove(AnglePair target) {
  if (auto s = CheckTarget(target); !s.ok()) return s;
  TemplateValues v;
  v.Set(TemplateValue::kAlpha, target.alpha_deg);
  v.Set(TemplateValue::kBeta, target.beta_deg);
  auto r = Request(CommandOp::kMove, v);
  if (!r.ok()) return MakeError(r.error().code, "command move: " + r.error().message);
  return OkStatus();
}

TurntableStatus CommandAxisController::DecodeStatusValues(const TemplateValues& v, CommandOp op) const {
  const auto fault = v.Has(TemplateValue::kFaultCode)
                         ? static_cast<uint16_t>(std::clamp(v.Get(TemplateValue::kFaultCode), 0.0, 65535.0))
                         : uint16_t{0};
  const auto word = [&](const std::string& name) {
    const auto it = v.words.find(name);
    const double raw = it == v.words.end() ? 0.0 : std::clamp(it->second, 0.0, 4294967295.0);
    return static_cast<uint32_t>(raw);
  };
  if (set_.HasStatusFlags()) {
    auto flag = [&](size_t k) { return set_.status_flags[k] && set_.status_flags[k]->Eval(v.words); };
    TurntableStatus s;
    s.enabled = flag(0);
    s.moving = flag(1);
    s.in_position = flag(2);
    s.fault = flag(3);
    s.estop = flag(4);
    s.limit = flag(5);
    s.homed = flag(6);
    s.fault_code = fault;
    s.raw = static_cast<uint16_t>(word("status") & 0xFFFF);
    return s;
  }
  // Tokens set the flags in StatusFlagNames() order: the default bit numbers.
  const ValueConverter* c = set_.op(op).ReadConverterOf(TemplateValue::kStatus);
  const bool tokens = c && c->kind == ValueConverter::Kind::kTokens;
  return DecodeStatus(static_cast<uint16_t>(word("status") & 0xFFFF), fault, tokens ? StatusBits{} : set_.status_bits);
}

Result<TurntableStatus> CommandAxisController::StatusRequest(CommandOp op, TemplateValues* values) {
  auto r = Request(op, {});
  if (!r.ok()) return r.error();
  if (values) *values = *r;
  return DecodeStatusValues(*r, op);
}

Result<TurntableStatus> CommandAxisController::ReadStatus() { return StatusRequest(CommandOp::kReadStatus, nullptr); }

Result<EncoderReading> CommandAxisController::ReadAngles() {
  const CommandOp op = set_.Has(CommandOp::kReadEncoders) ? CommandOp::kReadEncoders : CommandOp::kReadState;
  auto r = Request(op, {});
  if (!r.ok()) return r.error();
  EncoderReading e;
  e.time = Clock::now();
  e.angles = {r->Get(TemplateValue::kAlpha), r->Get(TemplateValue::kBeta)};
  return e;
}

Result<ControllerState> CommandAxisController::ReadState() {
  ControllerState s;
  if (set_.Has(CommandOp::kReadState)) {
    TemplateValues v;
    auto st = StatusRequest(CommandOp::kReadState, &v);
    if (!st.ok()) return st.error();
    s.status = *st;
    s.reading.time = Clock::now();
    s.reading.angles = {v.Get(TemplateValue::kAlpha), v.Get(TemplateValue::kBeta)};
    return s;
  }
  auto st = ReadStatus();
  if (!st.ok()) return st.error();
  auto a = ReadAngles();
  if (!a.ok()) return a.error();
  s.status = *st;
  s.reading = *a;
  return s;
}

}  // namespace standcal::drivers
