#include "modbus_axis_controller.hpp"

#include "number_text.hpp"

#include <modbus/modbus.h>
#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <cmath>

#include "standcal/drivers/reconnect_backoff.hpp"

namespace standcal::drivers {

using Clock = std::chrono::steady_clock;

namespace {
std::string Num(double v, int decimals = 6) { return detail::FixedText(v, decimals); }
std::string Angles(const AnglePair& a) { return detail::AnglesText(a); }
bool IsException(int err) { return err >= EMBXILFUN && err <= EMBXGTAR; }
// Modbus Application Protocol V1.1b3 §7: 04 server device failure, 05
// acknowledge (long operation under way), 06 server device busy, 0A/0B
// gateway path / target failed — ask again later; 01 illegal function, 02
// illegal data address, 03 illegal data value, 08 memory parity error —
// the request itself is refused (a register map that does not fit).
bool IsTransientException(int err) {
  return err == EMBXSFAIL || err == EMBXACK || err == EMBXSBUSY || err == EMBXGPATH || err == EMBXGTAR;
}
// Sorted ranges [address, address+words) merged into requests of <= 125 registers.
struct Span {
  uint16_t first;
  uint16_t count;
};
std::vector<Span> Group(std::vector<std::pair<uint16_t, int>> fields) {
  std::sort(fields.begin(), fields.end());
  std::vector<Span> out;
  for (auto [addr, words] : fields) {
    const uint32_t end = addr + words;  // exclusive
    if (!out.empty() && end - out.back().first <= MODBUS_MAX_READ_REGISTERS) {
      out.back().count =
          static_cast<uint16_t>(std::max<uint32_t>(out.back().first + out.back().count, end) - out.back().first);
    } else {
      out.push_back({addr, static_cast<uint16_t>(words)});
    }
  }
  return out;
}
// A float32 encoder register can hold NaN or inf bit patterns (a controller
// fault, a wrong word order). Such a reading must not reach the deadband
// comparisons (NaN compares false), so it is a protocol error like a bad CRC.
Status NonFiniteAngles(const AnglePair& a) {
  if (std::isfinite(a.alpha_deg) && std::isfinite(a.beta_deg)) return OkStatus();
  return MakeError(Error::Code::kProtocol, "encoder registers decode to a non-finite angle (alpha " + Num(a.alpha_deg) +
                                               ", beta " + Num(a.beta_deg) +
                                               "): check turntable.registers type and word_order");
}
}  // namespace

ModbusAxisController::ModbusAxisController(const TurntableOptions& options) : o_(options) {}

ModbusAxisController::~ModbusAxisController() { Disconnect(); }

void ModbusAxisController::SetAbortCheck(std::function<bool()> should_abort) {
  std::lock_guard lock(io_mutex_);
  should_abort_ = std::move(should_abort);
}

std::string ModbusAxisController::Describe() const {
  if (o_.transport == ModbusTransport::kTcp)
    return "modbus-tcp " + o_.tcp.host + ":" + std::to_string(o_.tcp.port) + " unit " + std::to_string(o_.tcp.unit_id);
  const auto& r = o_.rtu;
  return "modbus-rtu " + r.device + " " + std::to_string(r.baud) + " " + std::to_string(r.data_bits) + r.parity +
         std::to_string(r.stop_bits) + " slave " + std::to_string(r.slave_id) + (r.rs485 ? " rs485" : "");
}

bool ModbusAxisController::IsConnected() const {
  std::lock_guard lock(io_mutex_);
  return ctx_ != nullptr;
}

std::string ModbusAxisController::FaultCodeText(uint16_t code) const { return drivers::FaultCodeText(code); }

void ModbusAxisController::DropConnection() {
  if (ctx_) {
    modbus_close(ctx_);
    modbus_free(ctx_);
  }
  ctx_ = nullptr;
  dirty_ = false;
}

void ModbusAxisController::Disconnect() {
  std::lock_guard lock(io_mutex_);
  DropConnection();
}

Status ModbusAxisController::ConnectOnce() {
  DropConnection();
  if (Status v = o_.Validate(); !v) return v.error();
  modbus_t* ctx = nullptr;
  if (o_.transport == ModbusTransport::kTcp) {
    ctx = modbus_new_tcp_pi(o_.tcp.host.c_str(), std::to_string(o_.tcp.port).c_str());
  } else {
    const auto& r = o_.rtu;
    ctx = modbus_new_rtu(r.device.c_str(), r.baud, r.parity, r.data_bits, r.stop_bits);
  }
  if (!ctx)
    return MakeError(Error::Code::kInvalidArgument,
                     Where() + ": cannot create the Modbus context: " + modbus_strerror(errno));
  const int id = o_.transport == ModbusTransport::kTcp ? o_.tcp.unit_id : o_.rtu.slave_id;
  auto seconds = [](double s, uint32_t& sec, uint32_t& usec) {
    sec = static_cast<uint32_t>(s);
    usec = static_cast<uint32_t>(std::lround((s - sec) * 1e6));
    if (usec >= 1000000) {
      ++sec;
      usec -= 1000000;
    }
  };
  uint32_t rs, ru, bs, bu;
  seconds(o_.response_timeout_s, rs, ru);
  seconds(o_.byte_timeout_s, bs, bu);
  if (modbus_set_slave(ctx, id) == -1 || modbus_set_response_timeout(ctx, rs, ru) == -1 ||
      modbus_set_byte_timeout(ctx, bs, bu) == -1) {
    Error e = MakeError(Error::Code::kInvalidArgument, Where() + ": " + modbus_strerror(errno));
    modbus_free(ctx);
    return e;
  }
  if (modbus_connect(ctx) == -1) {
    Error e = MakeError(Error::Code::kNotConnected, Where() + ": cannot connect: " + modbus_strerror(errno));
    modbus_free(ctx);
    return e;
  }
  if (o_.transport == ModbusTransport::kRtu && o_.rtu.rs485 &&
      modbus_rtu_set_serial_mode(ctx, MODBUS_RTU_RS485) == -1) {
    Error e =
        MakeError(Error::Code::kIo, Where() + ": cannot set RS-485 mode (rtu.rs485: true): " + modbus_strerror(errno));
    modbus_close(ctx);
    modbus_free(ctx);
    return e;
  }
  ctx_ = ctx;
  return OkStatus();
}

Status ModbusAxisController::EnsureConnected() {
  if (ctx_) return OkStatus();
  Status s = ConnectWithBackoff(
      o_.reconnect, [this] { return ConnectOnce(); }, should_abort_, Where());
  if (!s.ok()) {
    if (s.error().code != Error::Code::kCancelled) RecordError(s.error());
    return s;
  }
  if (ever_connected_) stats_.Reconnected();
  ever_connected_ = true;
  return s;
}

Status ModbusAxisController::Connect() {
  std::lock_guard lock(io_mutex_);
  DropConnection();
  return EnsureConnected();
}

Error ModbusAxisController::Fail(const std::string& what, int err) {
  const bool tcp = o_.transport == ModbusTransport::kTcp;
  Error e;
  std::string msg = Where() + ": " + what + ": ";
  if (err == ETIMEDOUT) {
    e.code = Error::Code::kTimeout;
    msg += "no reply within " + Num(o_.response_timeout_s, 3) + " s (" + modbus_strerror(err) + ")";
  } else if (IsException(err)) {
    e.code = IsTransientException(err) ? Error::Code::kBusy : Error::Code::kRefused;
    msg += std::string("exception reply: ") + modbus_strerror(err);
  } else if (err == EMBBADCRC) {
    e.code = Error::Code::kIo;
    msg += std::string("reply with a bad CRC (") + modbus_strerror(err) + ")";
  } else if (err == EMBBADDATA || err == EMBBADEXC || err == EMBUNKEXC || err == EMBMDATA || err == EMBBADSLAVE) {
    e.code = Error::Code::kProtocol;
    msg += std::string("malformed reply: ") + modbus_strerror(err);
  } else {
    e.code = Error::Code::kIo;
    msg += std::string("connection failed: ") + modbus_strerror(err);
  }
  e.message = msg;
  // After anything but a clean exception reply the byte stream may hold a late
  // or partial reply. TCP: start a fresh connection (reconnected on the next
  // request). RTU: drain the line before the next request; a port error closes it.
  if (!IsException(err)) {
    if (tcp || (e.code == Error::Code::kIo && err != EMBBADCRC))
      DropConnection();
    else
      dirty_ = true;
  }
  RecordError(e);
  return e;
}

Status ModbusAxisController::Read(uint16_t address, uint16_t count, uint16_t* out, Clock::time_point* when) {
  if (auto s = EnsureConnected(); !s.ok()) return s;
  DrainIfDirty();
  const auto start = Clock::now();
  const int rc = modbus_read_registers(ctx_, address, count, out);
  if (rc == -1) return Fail("read " + std::to_string(count) + " registers at " + std::to_string(address), errno);
  if (rc != count) {
    Error e =
        MakeError(Error::Code::kProtocol, Where() + ": read at " + std::to_string(address) + ": got " +
                                              std::to_string(rc) + " registers, asked for " + std::to_string(count));
    RecordError(e);
    return e;
  }
  if (when) *when = Clock::now();
  stats_.Ok(false, start);
  return OkStatus();
}

void ModbusAxisController::DrainIfDirty() {
  if (!dirty_ || !ctx_) return;
  // RTU after an error: discard stale bytes until the line has been quiet a moment.
  const int fd = modbus_get_socket(ctx_);
  const auto limit = Clock::now() + std::chrono::duration<double>(o_.response_timeout_s);
  do {
    modbus_flush(ctx_);
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) break;
  } while (Clock::now() < limit);
  dirty_ = false;
}

Status ModbusAxisController::Write(uint16_t address, const uint16_t* values, uint16_t count, bool multiple) {
  if (auto s = EnsureConnected(); !s.ok()) return s;
  DrainIfDirty();
  const auto start = Clock::now();
  const bool single = count == 1 && !multiple;
  const int rc = single ? modbus_write_register(ctx_, address, values[0])        // 0x06
                        : modbus_write_registers(ctx_, address, count, values);  // 0x10
  if (rc == -1) {
    return Fail(
        (single ? "write register " : "write " + std::to_string(count) + " registers at ") + std::to_string(address),
        errno);
  }
  stats_.Ok(true, start);
  return OkStatus();
}

Result<std::vector<uint16_t>> ModbusAxisController::ReadRegisters(uint16_t address, uint16_t count) {
  if (count == 0 || count > MODBUS_MAX_READ_REGISTERS)
    return MakeError(Error::Code::kInvalidArgument, "read count must be 1..125");
  std::vector<uint16_t> v(count);
  std::lock_guard lock(io_mutex_);
  if (auto s = Read(address, count, v.data(), nullptr); !s.ok()) return s.error();
  return v;
}

Status ModbusAxisController::WriteRegisters(uint16_t address, const std::vector<uint16_t>& values) {
  if (values.empty() || values.size() > MODBUS_MAX_WRITE_REGISTERS)
    return MakeError(Error::Code::kInvalidArgument, "write count must be 1..123");
  std::lock_guard lock(io_mutex_);
  return Write(address, values.data(), static_cast<uint16_t>(values.size()), /*multiple=*/true);
}

Status ModbusAxisController::WriteRegister(uint16_t address, uint16_t value) {
  std::lock_guard lock(io_mutex_);
  return Write(address, &value, 1);
}

Status ModbusAxisController::Command(MotionCommand command) {
  const CommandCodes& c = o_.registers.commands;
  uint16_t code = 0;
  switch (command) {
    case MotionCommand::kEnable:
      code = c.enable;
      break;
    case MotionCommand::kDisable:
      code = c.disable;
      break;
    case MotionCommand::kStop:
      code = c.stop;
      break;
    case MotionCommand::kEstopReset:
      code = c.estop_reset;
      break;
    case MotionCommand::kFaultReset:
      code = c.fault_reset;
      break;
    case MotionCommand::kHome:
      code = c.home;
      break;
  }
  std::lock_guard lock(io_mutex_);
  Status s = Write(o_.registers.command, &code, 1);
  if (!s.ok()) return MakeError(s.error().code, "command " + std::string(ToString(command)) + ": " + s.error().message);
  return s;
}

Status ModbusAxisController::CheckTarget(AnglePair target) const {
  uint16_t w[2];
  if (auto s = EncodeAngle(target.alpha_deg, o_.registers.alpha_target, w); !s.ok())
    return MakeError(Error::Code::kInvalidArgument, "alpha target: " + s.error().message);
  if (auto s = EncodeAngle(target.beta_deg, o_.registers.beta_target, w); !s.ok())
    return MakeError(Error::Code::kInvalidArgument, "beta target: " + s.error().message);
  return OkStatus();
}

Status ModbusAxisController::StartMove(AnglePair target) {
  const RegisterMap& m = o_.registers;
  uint16_t wa[2], wb[2];
  if (auto s = CheckTarget(target); !s.ok()) return s;
  (void)EncodeAngle(target.alpha_deg, m.alpha_target, wa);
  (void)EncodeAngle(target.beta_deg, m.beta_target, wb);
  Status written = [&]() -> Status {
    std::lock_guard lock(io_mutex_);
    const int na = m.alpha_target.Words(), nb = m.beta_target.Words();
    if (m.alpha_target.address + na == m.beta_target.address || m.beta_target.address + nb == m.alpha_target.address) {
      // Contiguous: both targets in one 0x10 request.
      uint16_t buf[4];
      const bool alpha_first = m.alpha_target.address < m.beta_target.address;
      std::copy(alpha_first ? wa : wb, (alpha_first ? wa : wb) + (alpha_first ? na : nb), buf);
      std::copy(alpha_first ? wb : wa, (alpha_first ? wb : wa) + (alpha_first ? nb : na),
                buf + (alpha_first ? na : nb));
      return Write(std::min(m.alpha_target.address, m.beta_target.address), buf, static_cast<uint16_t>(na + nb));
    }
    if (auto s = Write(m.alpha_target.address, wa, static_cast<uint16_t>(na)); !s.ok()) return s;
    return Write(m.beta_target.address, wb, static_cast<uint16_t>(nb));
  }();
  if (!written.ok())
    return MakeError(written.error().code,
                     "move to " + Angles(target) + ": writing targets: " + written.error().message);
  std::lock_guard lock(io_mutex_);
  const uint16_t code = m.commands.move;
  Status s = Write(m.command, &code, 1);
  if (!s.ok()) return MakeError(s.error().code, "command move: " + s.error().message);
  return s;
}

Status ModbusAxisController::ReadFields(const std::vector<std::pair<uint16_t, int>>& fields,
                                        std::map<uint16_t, uint16_t>& regs, Clock::time_point* when) {
  for (const Span& g : Group(fields)) {  // one request for fields within 125 registers
    uint16_t buf[MODBUS_MAX_READ_REGISTERS];
    if (auto s = Read(g.first, g.count, buf, when); !s.ok()) return s;
    for (uint16_t i = 0; i < g.count; ++i) regs[static_cast<uint16_t>(g.first + i)] = buf[i];
  }
  return OkStatus();
}

namespace {
double At(std::map<uint16_t, uint16_t>& regs, const AxisRegister& r) {
  uint16_t w[2] = {regs[r.address], regs[static_cast<uint16_t>(r.address + 1)]};
  return DecodeAngle(w, r);
}
}  // namespace

Result<ControllerState> ModbusAxisController::ReadState() {
  const RegisterMap& m = o_.registers;
  std::map<uint16_t, uint16_t> regs;
  ControllerState p;
  {
    std::lock_guard lock(io_mutex_);
    if (auto s = ReadFields({{m.status, 1},
                             {m.fault_code, 1},
                             {m.alpha_actual.address, m.alpha_actual.Words()},
                             {m.beta_actual.address, m.beta_actual.Words()}},
                            regs, &p.reading.time);
        !s.ok())
      return s.error();
  }
  p.status = DecodeStatus(regs[m.status], regs[m.fault_code], m.status_bits);
  p.reading.angles = {At(regs, m.alpha_actual), At(regs, m.beta_actual)};
  if (auto e = NonFiniteAngles(p.reading.angles); !e.ok()) return e.error();
  return p;
}

Result<EncoderReading> ModbusAxisController::ReadAngles() {
  const RegisterMap& m = o_.registers;
  std::map<uint16_t, uint16_t> regs;
  EncoderReading r;
  {
    std::lock_guard lock(io_mutex_);
    if (auto s = ReadFields(
            {{m.alpha_actual.address, m.alpha_actual.Words()}, {m.beta_actual.address, m.beta_actual.Words()}}, regs,
            &r.time);
        !s.ok())
      return s.error();
  }
  r.angles = {At(regs, m.alpha_actual), At(regs, m.beta_actual)};
  if (auto e = NonFiniteAngles(r.angles); !e.ok()) return e.error();
  return r;
}

Result<TurntableStatus> ModbusAxisController::ReadStatus() {
  const RegisterMap& m = o_.registers;
  std::map<uint16_t, uint16_t> regs;
  {
    std::lock_guard lock(io_mutex_);
    if (auto s = ReadFields({{m.status, 1}, {m.fault_code, 1}}, regs, nullptr); !s.ok()) return s.error();
  }
  return DecodeStatus(regs[m.status], regs[m.fault_code], m.status_bits);
}

}  // namespace standcal::drivers
