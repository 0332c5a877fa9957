#include "command_axis_controller.hpp"

#include <algorithm>
#include <cmath>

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
  if (auto v = o_.command.Validate(); !v.empty()) return MakeError(Error::Code::kInvalidArgument, v);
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
  return EnsureConnected();
}

void CommandAxisController::Recover() {
  if (o_.command.transport == CommandOptions::Transport::kTcp)
    link_.Close();  // reconnected on the next request: a late reply dies with the old connection
  else
    link_.Drain(std::chrono::milliseconds(set_.drain_ms), std::chrono::milliseconds(set_.reply_timeout_ms));
}

Result<TemplateValues> CommandAxisController::Request(CommandOp op, TemplateValues values) {
  const CommandOperation& o = set_.op(op);
  const std::string name = ToString(op);
  if (!o.present)
    return MakeError(Error::Code::kInvalidArgument,
                     describe_ + ": the command set " + set_.name + " has no " + name + " operation");
  if (address_ >= 0) values.Set(TemplateValue::kAddress, static_cast<double>(address_));
  auto request = o.send.Format(values);
  if (!request.ok())
    return MakeError(Error::Code::kInvalidArgument, describe_ + ": " + name + ": " + request.error().message);
  auto address_ok = [&](const TemplateValues& v, std::string* why) {
    if (!v.Has(TemplateValue::kAddress) || v.Get(TemplateValue::kAddress) == static_cast<double>(address_)) return true;
    if (why)
      *why = "reply from address " + std::to_string(static_cast<long>(v.Get(TemplateValue::kAddress))) + ", expected " +
             std::to_string(address_);
    return false;
  };
  std::lock_guard lock(io_mutex_);
  Error last;
  const int attempts = set_.retries + 1;
  for (int attempt = 1; attempt <= attempts; ++attempt) {
    if (auto s = EnsureConnected(); !s.ok()) return s.error();
    const auto start = Clock::now();
    auto reply = link_.Transact(*request, std::chrono::milliseconds(set_.reply_timeout_ms));
    if (!reply.ok()) {
      last = reply.error();
      last.message = describe_ + ": " + name + ": " + last.message;
      stats_.Failed(last);
      Recover();
      continue;
    }
    TemplateValues got;
    std::string why;
    if (o.reply.Match(*reply, got, &why) && address_ok(got, &why)) {
      stats_.Ok(!IsRead(op), start);
      return got;
    }
    for (const ErrorReply& e : set_.errors) {
      TemplateValues ev;
      if (!e.reply.Match(*reply, ev, nullptr) || !address_ok(ev, nullptr)) continue;
      std::string text = e.text;
      if (ev.Has(TemplateValue::kCode)) {
        const auto code = static_cast<long>(ev.Get(TemplateValue::kCode));
        text += " code " + std::to_string(code);
        if (const auto it = e.codes.find(code); it != e.codes.end()) text += " (" + it->second + ")";
      }
      if (!ev.text.empty()) text += ": " + ev.text;
      Error refused =
          MakeError(Error::Code::kProtocol, describe_ + ": controller refused " + name + " ('" + ShowBytes(*request) +
                                                "'): " + text + "; reply '" + ShowBytes(*reply) + "'");
      stats_.Failed(refused);
      return refused;
    }
    last = MakeError(Error::Code::kProtocol, describe_ + ": unexpected reply to " + name + " ('" + ShowBytes(*request) +
                                                 "'): '" + ShowBytes(*reply) + "' (" + why + ")");
    stats_.Failed(last);
    Recover();
  }
  if (attempts > 1) last.message += " (" + std::to_string(attempts) + " attempts)";
  return last;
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
  const CommandTemplate& t = set_.op(CommandOp::kMove).send;
  for (auto [v, deg, which] : {std::tuple{TemplateValue::kAlpha, target.alpha_deg, "alpha"},
                               std::tuple{TemplateValue::kBeta, target.beta_deg, "beta"}}) {
    const ValueConverter* c = t.ConverterOf(v);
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

TurntableStatus CommandAxisController::DecodeStatusValues(const TemplateValues& v, const StatusBits& bits) const {
  const double raw = std::clamp(v.Get(TemplateValue::kStatus), 0.0, 4294967295.0);
  const auto word = static_cast<uint32_t>(raw);
  const auto fault = v.Has(TemplateValue::kFaultCode)
                         ? static_cast<uint16_t>(std::clamp(v.Get(TemplateValue::kFaultCode), 0.0, 65535.0))
                         : uint16_t{0};
  return DecodeStatus(static_cast<uint16_t>(word & 0xFFFF), fault, bits);
}

Result<TurntableStatus> CommandAxisController::StatusRequest(CommandOp op, TemplateValues* values) {
  auto r = Request(op, {});
  if (!r.ok()) return r.error();
  // Tokens set the flags in StatusFlagNames() order: the default bit numbers.
  const ValueConverter* c = set_.op(op).reply.ConverterOf(TemplateValue::kStatus);
  const bool tokens = c && c->kind == ValueConverter::Kind::kTokens;
  if (values) *values = *r;
  return DecodeStatusValues(*r, tokens ? StatusBits{} : set_.status_bits);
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
