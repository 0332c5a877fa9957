#include "standcal/drivers/modbus_turntable.hpp"

#include <modbus/modbus.h>
#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <map>
#include <sstream>
#include <thread>

#include "standcal/config/section.hpp"

namespace standcal::drivers {

using Clock = std::chrono::steady_clock;

namespace {
std::string Num(double v, int precision = 6) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(precision);
  s << v;
  return s.str();
}
std::string Angles(const AnglePair& a) { return "(" + Num(a.alpha_deg, 4) + ", " + Num(a.beta_deg, 4) + ") deg"; }
double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }
bool IsException(int err) { return err >= EMBXILFUN && err <= EMBXGTAR; }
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
      out.back().count = static_cast<uint16_t>(std::max<uint32_t>(out.back().first + out.back().count, end) -
                                               out.back().first);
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
  return MakeError(Error::Code::kProtocol, "encoder registers decode to a non-finite angle (alpha " +
                                               Num(a.alpha_deg) + ", beta " + Num(a.beta_deg) +
                                               "): check turntable.registers type and word_order");
}
}  // namespace

// ---------------------------------------------------------------- options

std::string TurntableOptions::Validate() const {
  if (transport == ModbusTransport::kTcp) {
    if (tcp.host.empty()) return "turntable.tcp.host is empty";
    if (tcp.port < 1 || tcp.port > 65535) return "turntable.tcp.port must be 1..65535";
    if (tcp.unit_id < 0 || tcp.unit_id > 255) return "turntable.tcp.unit_id must be 0..255";
  } else {
    if (rtu.device.empty()) return "turntable.rtu.device is required for transport rtu";
    if (rtu.baud <= 0) return "turntable.rtu.baud must be > 0";
    if (rtu.parity != 'N' && rtu.parity != 'E' && rtu.parity != 'O') return "turntable.rtu.parity must be N, E or O";
    if (rtu.data_bits < 5 || rtu.data_bits > 8) return "turntable.rtu.data_bits must be 5..8";
    if (rtu.stop_bits != 1 && rtu.stop_bits != 2) return "turntable.rtu.stop_bits must be 1 or 2";
    if (rtu.slave_id < 1 || rtu.slave_id > 247) return "turntable.rtu.slave_id must be 1..247";
  }
  if (!(response_timeout_s > 0) || response_timeout_s > 3600) return "turntable.response_timeout_s must be in (0, 3600]";
  if (!(byte_timeout_s > 0) || byte_timeout_s > 3600) return "turntable.byte_timeout_s must be in (0, 3600]";
  if (!(deadband_deg > 0) || deadband_deg >= 180) return "turntable.deadband_deg must be in (0, 180)";
  if (retries < 0) return "turntable.retries must be >= 0";
  if (!(move_timeout_s > 0)) return "turntable.move_timeout_s must be > 0";
  if (!(command_timeout_s > 0)) return "turntable.command_timeout_s must be > 0";
  if (poll_interval_ms < 1) return "turntable.poll_interval_ms must be >= 1";
  if (move_start_grace_ms < 0) return "turntable.move_start_grace_ms must be >= 0";
  if (max_poll_errors < 0) return "turntable.max_poll_errors must be >= 0";
  if (reconnect.initial_ms < 0 || reconnect.max_ms < reconnect.initial_ms)
    return "turntable.reconnect: need 0 <= initial_ms <= max_ms";
  if (reconnect.attempts < 1) return "turntable.reconnect.attempts must be >= 1";
  if (auto v = registers.Validate(); !v.empty()) return "turntable.registers: " + v;
  return "";
}

TurntableOptions TurntableOptions::FromYaml(const config::Section& s) {
  s.RejectUnknownKeys({"transport", "tcp", "rtu", "response_timeout_s", "byte_timeout_s", "deadband_deg",
                       "retries", "move_timeout_s", "command_timeout_s", "poll_interval_ms",
                       "move_start_grace_ms", "max_poll_errors", "reconnect", "registers"});
  TurntableOptions o;
  o.transport = s.Choice("transport", {"tcp", "rtu"}, "tcp") == "rtu" ? ModbusTransport::kRtu : ModbusTransport::kTcp;
  const config::Section tcp = s.Child("tcp");
  tcp.RejectUnknownKeys({"host", "port", "unit_id"});
  o.tcp.host = tcp.String("host", o.tcp.host);
  if (o.tcp.host.empty()) tcp.Fail("host", "must not be empty: the controller's IP address or host name");
  o.tcp.port = static_cast<int>(tcp.Integer("port", o.tcp.port, 1, 65535));
  o.tcp.unit_id = static_cast<int>(tcp.Integer("unit_id", o.tcp.unit_id, 0, 255));
  const config::Section rtu = s.Child("rtu");
  rtu.RejectUnknownKeys({"device", "baud", "parity", "data_bits", "stop_bits", "slave_id", "rs485"});
  if (o.transport == ModbusTransport::kRtu) {
    o.rtu.device = rtu.String("device");
    if (o.rtu.device.empty()) rtu.Fail("device", "must not be empty for transport rtu: a tty path, e.g. /dev/ttyUSB0");
  } else
    o.rtu.device = rtu.String("device", "");
  o.rtu.baud = static_cast<int>(rtu.Integer("baud", o.rtu.baud, 50, 4000000));
  o.rtu.parity = rtu.Choice("parity", {"N", "E", "O"}, "N")[0];
  o.rtu.data_bits = static_cast<int>(rtu.Integer("data_bits", o.rtu.data_bits, 5, 8));
  o.rtu.stop_bits = static_cast<int>(rtu.Integer("stop_bits", o.rtu.stop_bits, 1, 2));
  o.rtu.slave_id = static_cast<int>(rtu.Integer("slave_id", o.rtu.slave_id, 1, 247));
  o.rtu.rs485 = rtu.Boolean("rs485", false);
  o.response_timeout_s = s.Number("response_timeout_s", o.response_timeout_s, 0.001, 3600);
  o.byte_timeout_s = s.Number("byte_timeout_s", o.byte_timeout_s, 0.001, 3600);
  o.deadband_deg = s.Number("deadband_deg", o.deadband_deg, 1e-9, 179);
  o.retries = static_cast<int>(s.Integer("retries", o.retries, 0, 100));
  o.move_timeout_s = s.Number("move_timeout_s", o.move_timeout_s, 0.001, 86400);
  o.command_timeout_s = s.Number("command_timeout_s", o.command_timeout_s, 0.001, 3600);
  o.poll_interval_ms = static_cast<int>(s.Integer("poll_interval_ms", o.poll_interval_ms, 1, 60000));
  o.move_start_grace_ms = static_cast<int>(s.Integer("move_start_grace_ms", o.move_start_grace_ms, 0, 60000));
  o.max_poll_errors = static_cast<int>(s.Integer("max_poll_errors", o.max_poll_errors, 0, 1000));
  const config::Section rc = s.Child("reconnect");
  rc.RejectUnknownKeys({"initial_ms", "max_ms", "attempts"});
  o.reconnect.initial_ms = static_cast<int>(rc.Integer("initial_ms", o.reconnect.initial_ms, 0, 600000));
  o.reconnect.max_ms = static_cast<int>(rc.Integer("max_ms", o.reconnect.max_ms, 0, 600000));
  if (o.reconnect.max_ms < o.reconnect.initial_ms)
    rc.Fail("max_ms", "must be >= initial_ms (" + std::to_string(o.reconnect.initial_ms) + ")");
  o.reconnect.attempts = static_cast<int>(rc.Integer("attempts", o.reconnect.attempts, 1, 1000));
  o.registers = RegisterMap::FromYaml(s.Child("registers"));
  if (auto v = o.Validate(); !v.empty()) s.Fail("", v);
  return o;
}

// ---------------------------------------------------------------- turntable

ModbusTurntable::ModbusTurntable(TurntableOptions options) : options_(std::move(options)) {}

ModbusTurntable::~ModbusTurntable() { Disconnect(); }

void ModbusTurntable::SetAbortCheck(std::function<bool()> should_abort) {
  std::lock_guard lock(io_mutex_);
  should_abort_ = std::move(should_abort);
}

std::string ModbusTurntable::Describe() const {
  if (options_.transport == ModbusTransport::kTcp)
    return "modbus-tcp " + options_.tcp.host + ":" + std::to_string(options_.tcp.port) + " unit " +
           std::to_string(options_.tcp.unit_id);
  const auto& r = options_.rtu;
  return "modbus-rtu " + r.device + " " + std::to_string(r.baud) + " " + std::to_string(r.data_bits) + r.parity +
         std::to_string(r.stop_bits) + " slave " + std::to_string(r.slave_id) + (r.rs485 ? " rs485" : "");
}

std::string ModbusTurntable::Where() const { return Describe(); }

bool ModbusTurntable::IsConnected() const {
  std::lock_guard lock(io_mutex_);
  return ctx_ != nullptr;
}

IoStats ModbusTurntable::Stats() const {
  std::lock_guard lock(stats_mutex_);
  return stats_;
}

void ModbusTurntable::RecordOk(bool write, Clock::time_point start) {
  std::lock_guard lock(stats_mutex_);
  (write ? stats_.writes_ok : stats_.reads_ok)++;
  stats_.last_latency_ms = Ms(Clock::now() - start);
  stats_.max_latency_ms = std::max(stats_.max_latency_ms, stats_.last_latency_ms);
}

void ModbusTurntable::RecordError(const Error& e) {
  std::lock_guard lock(stats_mutex_);
  ++stats_.errors;
  stats_.last_error = std::string(ToString(e.code)) + ": " + e.message;
}

void ModbusTurntable::DropConnection() {
  if (ctx_) {
    modbus_close(ctx_);
    modbus_free(ctx_);
  }
  ctx_ = nullptr;
  dirty_ = false;
}

void ModbusTurntable::Disconnect() {
  std::lock_guard lock(io_mutex_);
  DropConnection();
}

Status ModbusTurntable::ConnectOnce() {
  DropConnection();
  if (auto v = options_.Validate(); !v.empty()) return MakeError(Error::Code::kInvalidArgument, v);
  modbus_t* ctx = nullptr;
  if (options_.transport == ModbusTransport::kTcp) {
    ctx = modbus_new_tcp_pi(options_.tcp.host.c_str(), std::to_string(options_.tcp.port).c_str());
  } else {
    const auto& r = options_.rtu;
    ctx = modbus_new_rtu(r.device.c_str(), r.baud, r.parity, r.data_bits, r.stop_bits);
  }
  if (!ctx)
    return MakeError(Error::Code::kInvalidArgument, Where() + ": cannot create the Modbus context: " +
                                                        modbus_strerror(errno));
  const int id = options_.transport == ModbusTransport::kTcp ? options_.tcp.unit_id : options_.rtu.slave_id;
  auto seconds = [](double s, uint32_t& sec, uint32_t& usec) {
    sec = static_cast<uint32_t>(s);
    usec = static_cast<uint32_t>(std::lround((s - sec) * 1e6));
    if (usec >= 1000000) {
      ++sec;
      usec -= 1000000;
    }
  };
  uint32_t rs, ru, bs, bu;
  seconds(options_.response_timeout_s, rs, ru);
  seconds(options_.byte_timeout_s, bs, bu);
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
  if (options_.transport == ModbusTransport::kRtu && options_.rtu.rs485 &&
      modbus_rtu_set_serial_mode(ctx, MODBUS_RTU_RS485) == -1) {
    Error e = MakeError(Error::Code::kIo, Where() + ": cannot set RS-485 mode (rtu.rs485: true): " +
                                              modbus_strerror(errno));
    modbus_close(ctx);
    modbus_free(ctx);
    return e;
  }
  ctx_ = ctx;
  return OkStatus();
}

Status ModbusTurntable::EnsureConnected() {
  if (ctx_) return OkStatus();
  const auto& rc = options_.reconnect;
  int delay = rc.initial_ms;
  Error last;
  for (int attempt = 1; attempt <= rc.attempts; ++attempt) {
    Status s = ConnectOnce();
    if (s.ok()) {
      if (ever_connected_) {
        std::lock_guard lock(stats_mutex_);
        ++stats_.reconnects;
      }
      ever_connected_ = true;
      return s;
    }
    last = s.error();
    if (last.code == Error::Code::kInvalidArgument || attempt == rc.attempts) break;
    // Back off; the abort hook can end the wait.
    const auto until = Clock::now() + std::chrono::milliseconds(delay);
    while (Clock::now() < until) {
      if (should_abort_ && should_abort_())
        return MakeError(Error::Code::kCancelled, Where() + ": reconnect cancelled; last error: " + last.message);
      std::this_thread::sleep_for(std::min<Clock::duration>(std::chrono::milliseconds(20), until - Clock::now()));
    }
    delay = std::min(rc.max_ms, std::max(1, delay * 2));
  }
  if (last.code != Error::Code::kInvalidArgument)
    last.message += " (gave up after " + std::to_string(rc.attempts) + " attempt" +
                    (rc.attempts == 1 ? "" : "s") + ")";
  RecordError(last);
  return last;
}

Status ModbusTurntable::Connect() {
  std::lock_guard lock(io_mutex_);
  DropConnection();
  return EnsureConnected();
}

Error ModbusTurntable::Fail(const std::string& what, int err) {
  const bool tcp = options_.transport == ModbusTransport::kTcp;
  Error e;
  std::string msg = Where() + ": " + what + ": ";
  if (err == ETIMEDOUT) {
    e.code = Error::Code::kTimeout;
    msg += "no reply within " + Num(options_.response_timeout_s, 3) + " s (" + modbus_strerror(err) + ")";
  } else if (IsException(err)) {
    e.code = Error::Code::kProtocol;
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

Status ModbusTurntable::Read(uint16_t address, uint16_t count, uint16_t* out, Clock::time_point* when) {
  if (auto s = EnsureConnected(); !s.ok()) return s;
  DrainIfDirty();
  const auto start = Clock::now();
  const int rc = modbus_read_registers(ctx_, address, count, out);
  if (rc == -1)
    return Fail("read " + std::to_string(count) + " registers at " + std::to_string(address), errno);
  if (rc != count) {
    Error e = MakeError(Error::Code::kProtocol, Where() + ": read at " + std::to_string(address) + ": got " +
                                                    std::to_string(rc) + " registers, asked for " +
                                                    std::to_string(count));
    RecordError(e);
    return e;
  }
  if (when) *when = Clock::now();
  RecordOk(false, start);
  return OkStatus();
}

void ModbusTurntable::DrainIfDirty() {
  if (!dirty_ || !ctx_) return;
  // RTU after an error: discard stale bytes until the line has been quiet a moment.
  const int fd = modbus_get_socket(ctx_);
  const auto limit = Clock::now() + std::chrono::duration<double>(options_.response_timeout_s);
  do {
    modbus_flush(ctx_);
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) break;
  } while (Clock::now() < limit);
  dirty_ = false;
}

Status ModbusTurntable::Write(uint16_t address, const uint16_t* values, uint16_t count, bool multiple) {
  if (auto s = EnsureConnected(); !s.ok()) return s;
  DrainIfDirty();
  const auto start = Clock::now();
  const bool single = count == 1 && !multiple;
  const int rc = single ? modbus_write_register(ctx_, address, values[0])  // 0x06
                        : modbus_write_registers(ctx_, address, count, values);  // 0x10
  if (rc == -1) {
    return Fail((single ? "write register " : "write " + std::to_string(count) + " registers at ") +
                    std::to_string(address),
                errno);
  }
  RecordOk(true, start);
  return OkStatus();
}

Result<std::vector<uint16_t>> ModbusTurntable::ReadRegisters(uint16_t address, uint16_t count) {
  if (count == 0 || count > MODBUS_MAX_READ_REGISTERS)
    return MakeError(Error::Code::kInvalidArgument, "read count must be 1..125");
  std::vector<uint16_t> v(count);
  std::lock_guard lock(io_mutex_);
  if (auto s = Read(address, count, v.data(), nullptr); !s.ok()) return s.error();
  return v;
}

Status ModbusTurntable::WriteRegisters(uint16_t address, const std::vector<uint16_t>& values) {
  if (values.empty() || values.size() > MODBUS_MAX_WRITE_REGISTERS)
    return MakeError(Error::Code::kInvalidArgument, "write count must be 1..123");
  std::lock_guard lock(io_mutex_);
  return Write(address, values.data(), static_cast<uint16_t>(values.size()), /*multiple=*/true);
}

Status ModbusTurntable::WriteRegister(uint16_t address, uint16_t value) {
  std::lock_guard lock(io_mutex_);
  return Write(address, &value, 1);
}

Status ModbusTurntable::Command(uint16_t code, const char* name) {
  std::lock_guard lock(io_mutex_);
  Status s = Write(options_.registers.command, &code, 1);
  if (!s.ok()) return MakeError(s.error().code, "command " + std::string(name) + ": " + s.error().message);
  return s;
}

Result<ModbusTurntable::Poll> ModbusTurntable::PollState() {
  const RegisterMap& m = options_.registers;
  const std::vector<std::pair<uint16_t, int>> fields = {{m.status, 1},
                                                        {m.fault_code, 1},
                                                        {m.alpha_actual.address, m.alpha_actual.Words()},
                                                        {m.beta_actual.address, m.beta_actual.Words()}};
  std::map<uint16_t, uint16_t> regs;
  Poll p;
  std::lock_guard lock(io_mutex_);
  for (const Span& g : Group(fields)) {
    uint16_t buf[MODBUS_MAX_READ_REGISTERS];
    if (auto s = Read(g.first, g.count, buf, &p.reading.time); !s.ok()) return s.error();
    for (uint16_t i = 0; i < g.count; ++i) regs[static_cast<uint16_t>(g.first + i)] = buf[i];
  }
  auto at = [&](const AxisRegister& r) {
    uint16_t w[2] = {regs[r.address], regs[static_cast<uint16_t>(r.address + 1)]};
    return DecodeAngle(w, r);
  };
  p.status = DecodeStatus(regs[m.status], regs[m.fault_code], m.status_bits);
  p.reading.angles = {at(m.alpha_actual), at(m.beta_actual)};
  if (auto e = NonFiniteAngles(p.reading.angles); !e.ok()) return e.error();
  return p;
}

Result<EncoderReading> ModbusTurntable::ReadAngles() {
  const RegisterMap& m = options_.registers;
  const auto groups = Group({{m.alpha_actual.address, m.alpha_actual.Words()},
                             {m.beta_actual.address, m.beta_actual.Words()}});
  std::map<uint16_t, uint16_t> regs;
  EncoderReading r;
  std::lock_guard lock(io_mutex_);
  for (const Span& g : groups) {  // one request for any map with both encoders within 125 registers
    uint16_t buf[MODBUS_MAX_READ_REGISTERS];
    if (auto s = Read(g.first, g.count, buf, &r.time); !s.ok()) return s.error();
    for (uint16_t i = 0; i < g.count; ++i) regs[static_cast<uint16_t>(g.first + i)] = buf[i];
  }
  auto at = [&](const AxisRegister& a) {
    uint16_t w[2] = {regs[a.address], regs[static_cast<uint16_t>(a.address + 1)]};
    return DecodeAngle(w, a);
  };
  r.angles = {at(m.alpha_actual), at(m.beta_actual)};
  if (auto e = NonFiniteAngles(r.angles); !e.ok()) return e.error();
  return r;
}

Result<TurntableStatus> ModbusTurntable::ReadStatus() {
  const RegisterMap& m = options_.registers;
  std::map<uint16_t, uint16_t> regs;
  std::lock_guard lock(io_mutex_);
  for (const Span& g : Group({{m.status, 1}, {m.fault_code, 1}})) {
    uint16_t buf[MODBUS_MAX_READ_REGISTERS];
    if (auto s = Read(g.first, g.count, buf, nullptr); !s.ok()) return s.error();
    for (uint16_t i = 0; i < g.count; ++i) regs[static_cast<uint16_t>(g.first + i)] = buf[i];
  }
  return DecodeStatus(regs[m.status], regs[m.fault_code], m.status_bits);
}

bool ModbusTurntable::Aborted(uint64_t stop_epoch) const {
  if (stop_epoch_.load() != stop_epoch) return true;
  std::function<bool()> f;
  {
    std::lock_guard lock(io_mutex_);
    f = should_abort_;
  }
  return f && f();
}

Result<TurntableStatus> ModbusTurntable::WaitStatus(const char* what,
                                                    const std::function<bool(const TurntableStatus&)>& done,
                                                    double timeout_s) {
  const uint64_t epoch = stop_epoch_.load();
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  int errors = 0;
  while (true) {
    auto st = ReadStatus();
    if (st.ok()) {
      errors = 0;
      if (done(*st)) return st;
    } else if (++errors > options_.max_poll_errors) {
      return st.error();
    }
    if (Clock::now() >= deadline) {
      std::string msg = Where() + ": " + what + " not reached within " + Num(timeout_s, 1) + " s";
      if (st.ok())
        msg += " (status 0x" + [&] {
          char b[8];
          std::snprintf(b, sizeof b, "%04x", st->raw);
          return std::string(b);
        }() + ", fault code " + std::to_string(st->fault_code) + " " + FaultCodeText(st->fault_code) + ")";
      return MakeError(Error::Code::kTimeout, msg);
    }
    if (Aborted(epoch)) return MakeError(Error::Code::kCancelled, Where() + ": " + what + ": cancelled");
    std::this_thread::sleep_for(std::chrono::milliseconds(options_.poll_interval_ms));
  }
}

namespace {
std::string FaultText(const TurntableStatus& s) {
  std::string bits;
  if (s.fault) bits += "fault ";
  if (s.estop) bits += "e-stop ";
  if (s.limit) bits += "limit ";
  return bits + "(fault code " + std::to_string(s.fault_code) + ": " + FaultCodeText(s.fault_code) + ")";
}
}  // namespace

Status ModbusTurntable::Enable() {
  auto st = ReadStatus();
  if (!st.ok()) return st.error();
  if (st->fault || st->estop)
    return MakeError(Error::Code::kDeviceFault, Where() + ": cannot enable: " + FaultText(*st) + "; reset the fault first");
  if (auto s = Command(options_.registers.commands.enable, "enable"); !s.ok()) return s;
  if (options_.registers.status_bits.enabled < 0) return OkStatus();
  auto r = WaitStatus("enabled bit", [](const TurntableStatus& s) { return s.enabled || s.fault || s.estop; },
                      options_.command_timeout_s);
  if (!r.ok()) return r.error();
  if (r->fault || r->estop)
    return MakeError(Error::Code::kDeviceFault, Where() + ": enable failed: " + FaultText(*r));
  return OkStatus();
}

Status ModbusTurntable::Disable() { return Command(options_.registers.commands.disable, "disable"); }

Status ModbusTurntable::Stop() {
  ++stop_epoch_;
  return Command(options_.registers.commands.stop, "stop");
}

Status ModbusTurntable::ResetFault() {
  auto st = ReadStatus();
  if (!st.ok()) return st.error();
  if (st->estop)
    if (auto s = Command(options_.registers.commands.estop_reset, "estop_reset"); !s.ok()) return s;
  if (auto s = Command(options_.registers.commands.fault_reset, "fault_reset"); !s.ok()) return s;
  auto r = WaitStatus("fault reset", [](const TurntableStatus& s) { return !s.fault && !s.estop; },
                      options_.command_timeout_s);
  if (!r.ok()) {
    if (r.error().code == Error::Code::kTimeout) {
      auto now = ReadStatus();
      return MakeError(Error::Code::kDeviceFault,
                       Where() + ": fault persists after reset" + (now.ok() ? ": " + FaultText(*now) : ""));
    }
    return r.error();
  }
  return OkStatus();
}

Status ModbusTurntable::Home() {
  if (auto s = Command(options_.registers.commands.home, "home"); !s.ok()) return s;
  if (options_.registers.status_bits.homed < 0) return OkStatus();
  auto r = WaitStatus("homed", [](const TurntableStatus& s) { return (s.homed && !s.moving) || s.fault || s.estop; },
                      options_.move_timeout_s);
  if (!r.ok()) {
    if (r.error().code == Error::Code::kCancelled || r.error().code == Error::Code::kTimeout) {
      (void)Command(options_.registers.commands.stop, "stop");
    }
    return r.error();
  }
  if (r->fault || r->estop) return MakeError(Error::Code::kDeviceFault, Where() + ": homing failed: " + FaultText(*r));
  return OkStatus();
}

Result<MoveReport> ModbusTurntable::MoveTo(AnglePair target) {
  const uint64_t epoch = stop_epoch_.load();
  const RegisterMap& m = options_.registers;
  const double db = options_.deadband_deg;
  if (!std::isfinite(target.alpha_deg) || !std::isfinite(target.beta_deg))
    return MakeError(Error::Code::kInvalidArgument, "move target " + Angles(target) + " is not finite");
  uint16_t wa[2], wb[2];
  if (auto s = EncodeAngle(target.alpha_deg, m.alpha_target, wa); !s.ok())
    return MakeError(Error::Code::kInvalidArgument, "alpha target: " + s.error().message);
  if (auto s = EncodeAngle(target.beta_deg, m.beta_target, wb); !s.ok())
    return MakeError(Error::Code::kInvalidArgument, "beta target: " + s.error().message);

  auto first = PollState();
  if (!first.ok()) return first.error();
  if (first->status.fault || first->status.estop)
    return MakeError(Error::Code::kDeviceFault,
                     Where() + ": cannot move: " + FaultText(first->status) + "; ResetFault() first");
  if (m.status_bits.enabled >= 0 && !first->status.enabled)
    return MakeError(Error::Code::kDeviceFault, Where() + ": cannot move: axes are not enabled (Enable() first)");

  auto stop_quietly = [&] { (void)Command(m.commands.stop, "stop"); };
  auto write_targets = [&]() -> Status {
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
    if (auto s = na == 1 ? Write(m.alpha_target.address, wa, 1) : Write(m.alpha_target.address, wa, 2); !s.ok())
      return s;
    return Write(m.beta_target.address, wb, static_cast<uint16_t>(nb));
  };

  EncoderReading last = first->reading;
  const int attempts = options_.retries + 1;
  for (int attempt = 1; attempt <= attempts; ++attempt) {
    if (Aborted(epoch)) {
      stop_quietly();
      return MakeError(Error::Code::kCancelled, Where() + ": move to " + Angles(target) + " cancelled");
    }
    if (auto s = write_targets(); !s.ok())
      return MakeError(s.error().code, "move to " + Angles(target) + ": writing targets: " + s.error().message);
    if (auto s = Command(m.commands.move, "move"); !s.ok()) return s.error();
    const auto t0 = Clock::now();
    const auto grace = std::chrono::milliseconds(options_.move_start_grace_ms);
    const auto timeout = std::chrono::duration<double>(options_.move_timeout_s);
    bool seen_moving = false;
    int errors = 0;
    while (true) {
      std::this_thread::sleep_for(std::chrono::milliseconds(options_.poll_interval_ms));
      if (Aborted(epoch)) {
        stop_quietly();
        return MakeError(Error::Code::kCancelled, Where() + ": move to " + Angles(target) + " cancelled at " +
                                                      Angles(last.angles));
      }
      const auto elapsed = Clock::now() - t0;
      auto p = PollState();
      if (!p.ok()) {
        if (++errors > options_.max_poll_errors) {
          stop_quietly();
          return MakeError(p.error().code, "move to " + Angles(target) + ": " + std::to_string(errors) +
                                               " polls failed in a row; last: " + p.error().message);
        }
        if (elapsed > timeout) {
          stop_quietly();
          return MakeError(Error::Code::kTimeout, "move to " + Angles(target) + " not finished after " +
                                                      Num(options_.move_timeout_s, 1) + " s; last poll: " +
                                                      p.error().message);
        }
        continue;
      }
      errors = 0;
      last = p->reading;
      const TurntableStatus& st = p->status;
      if (st.fault || st.estop || st.limit)
        return MakeError(Error::Code::kDeviceFault, Where() + ": move to " + Angles(target) + " stopped by " +
                                                        FaultText(st) + " at " + Angles(last.angles));
      if (st.moving) seen_moving = true;
      const double ea = AngleErrorDeg(last.angles.alpha_deg, target.alpha_deg);
      const double eb = AngleErrorDeg(last.angles.beta_deg, target.beta_deg);
      const bool in_deadband = std::fabs(ea) <= db && std::fabs(eb) <= db;
      const bool settled = !st.moving && (seen_moving || elapsed >= grace);
      if (!st.moving && in_deadband && (settled || st.in_position))
        return MoveReport{target, last, attempt};
      if (settled) break;  // stopped outside the deadband: re-command
      if (elapsed > timeout) {
        stop_quietly();
        return MakeError(Error::Code::kTimeout, Where() + ": move to " + Angles(target) + " not finished after " +
                                                    Num(options_.move_timeout_s, 1) + " s (attempt " +
                                                    std::to_string(attempt) + "); at " + Angles(last.angles) +
                                                    (st.moving ? ", still moving" : ""));
      }
    }
  }
  const double ea = AngleErrorDeg(last.angles.alpha_deg, target.alpha_deg);
  const double eb = AngleErrorDeg(last.angles.beta_deg, target.beta_deg);
  return MakeError(Error::Code::kMissedTarget,
                   Where() + ": missed target after " + std::to_string(attempts) + " attempt" +
                       (attempts == 1 ? "" : "s") + ": target " + Angles(target) + ", actual " +
                       Angles(last.angles) + ", error (" + Num(ea, 4) + ", " + Num(eb, 4) + ") deg, deadband " +
                       Num(db, 4) + " deg");
}

}  // namespace standcal::drivers
