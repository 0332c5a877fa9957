#include "standcal/sim/simulator.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <modbus/modbus-rtu.h>
#include <modbus/modbus-tcp.h>
#include <modbus/modbus.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>

#include <spdlog/spdlog.h>

#include "standcal/sim/pty.hpp"
#include "standcal/sim/registers.hpp"
#include "standcal/sim/rig.hpp"

namespace standcal::sim {

using Clock = std::chrono::steady_clock;

namespace {
uint16_t Hi(int32_t v) { return static_cast<uint16_t>(static_cast<uint32_t>(v) >> 16); }
uint16_t Lo(int32_t v) { return static_cast<uint16_t>(static_cast<uint32_t>(v) & 0xFFFF); }
int32_t Join(uint16_t hi, uint16_t lo) { return static_cast<int32_t>((static_cast<uint32_t>(hi) << 16) | lo); }
uint16_t Get16(const uint8_t* p) { return static_cast<uint16_t>(p[0] << 8 | p[1]); }
}  // namespace

struct Simulator::Impl final : CommandPort {
  explicit Impl(SimOptions opt) : o(std::move(opt)), rig(o) {
    rig.SetOwnerFaultHandler([this](const OwnerFault& f) { OwnerFaultLocked(f); });
  }

  // ---- state (guarded by mu) ----
  SimOptions o;
  Endpoints ep;
  mutable std::mutex mu;
  Rig rig;                       // the stand and the block, the physics knobs, faults.schedule
  uint16_t pending_gone_ms = 0;  // a scheduled block_port_gone_ms, for the physics thread
  uint16_t last_command = 0;
  Clock::time_point refuse_until{};
  bool refuse_pending = false;  // knob 104 written: close connections after the reply
  ServerStats stats;

  // ---- endpoints ----
  // One serial line per block (SimOptions::Block(i)), written by the physics thread.
  struct BlockLine {
    Pty pty;
    std::vector<uint8_t> backlog;  // bytes the pty has not taken yet
    std::optional<Clock::time_point> ldisc_full_since;
  };
  std::vector<std::unique_ptr<BlockLine>> block_lines;
  std::string block_link_dir;  // with a scheduled block_port_gone_ms: the block paths are symlinks in here
  bool block_gone = false;     // physics thread only
  Clock::time_point block_back_at{};
  Pty rtu_server_pty, rtu_client_pty;
  std::unique_ptr<PtyRelay> relay;
  modbus_t* ctx = nullptr;
  modbus_mapping_t* map = nullptr;
  int listen_fd = -1;
  std::vector<int> clients;

  // ---- threads ----
  std::atomic<bool> stop{false};
  std::mutex stop_mu;
  std::condition_variable stop_cv;
  std::thread physics_thread, server_thread;
  std::atomic<bool> physics_realtime{false};
  bool started = false;

  std::string Start();
  void Stop();
  bool SleepFor(std::chrono::milliseconds d);  // false if stopping

  // physics
  void PhysicsLoop();
  // Link knobs and pseudo-knobs the rig passes on (knob 104, port gone, controller restart).
  void OwnerFaultLocked(const OwnerFault& f);
  void RefuseConnectionsLocked(uint16_t ms);
  void BlockPortGone(uint16_t ms);  // physics thread
  void BlockPortBackIfDue();        // physics thread
  std::string BlockLinkPath(size_t block) const;
  std::string LinkBlockPath(size_t block);
  // Hands block `block`'s new bytes to its pty (physics thread).
  void WriteBlockLine(size_t block, const std::vector<uint8_t>& bytes, uint64_t steps,
                      Clock::time_point* next_loss_warning);

  // modbus
  std::string OpenTcp(int port, int* bound_port);
  void CloseTcp();
  void TcpLoop();
  void RtuLoop();
  // Serves one request on `c`; returns false when the connection must be closed.
  void Serve(modbus_t* c, const uint8_t* q, int len, bool tcp);
  void FillMappingLocked();
  std::string ApplyWriteLocked(int addr, uint16_t v);
  bool ConsumeCorrupt();
  // RTU: one entry per reply handed to the relay, in order: corrupt its CRC?
  std::deque<bool> corrupt_queue;

  // command set (`command:`): the request knobs 100–104 act on it, not on Modbus
  std::unique_ptr<CommandServer> command_server;
  bool command_refuse_pending = false;
  bool CommandServed() const { return o.command.enabled; }
  Faults NextRequest() override;
  std::string Command(uint16_t command) override;
  std::string Move(double alpha_deg, double beta_deg) override;
  std::pair<double, double> Encoders() override;
  std::pair<uint16_t, uint16_t> Status() override;
  std::array<AxisState, 2> Axes() override;
  std::pair<double, double> Targets() override;
  bool RefuseMove() override;
  bool RefuseConnections(bool* pending) override;
};

// ---------------------------------------------------------------- command set

CommandPort::Faults Simulator::Impl::NextRequest() {
  std::lock_guard<std::mutex> l(mu);
  auto& knobs = rig.knobs();
  Faults f;
  if (knobs[reg::kDropRequests] > 0) {
    --knobs[reg::kDropRequests];
    f.drop = true;
    return f;
  }
  if (knobs[reg::kExceptionReplies] > 0) {
    --knobs[reg::kExceptionReplies];
    f.refuse = true;
  }
  if (knobs[reg::kCorruptCrc] > 0) {
    --knobs[reg::kCorruptCrc];
    f.garble = true;
  }
  if (knobs[reg::kFatalReplies] > 0) {
    --knobs[reg::kFatalReplies];
    f.fatal = true;
  }
  f.delay_ms = knobs[reg::kResponseDelayMs];
  return f;
}

std::string Simulator::Impl::Command(uint16_t command) {
  std::lock_guard<std::mutex> l(mu);
  return ApplyWriteLocked(reg::kCommand, command);
}

std::string Simulator::Impl::Move(double alpha_deg, double beta_deg) {
  std::lock_guard<std::mutex> l(mu);
  auto counts = [](double deg) {
    return static_cast<int32_t>(std::clamp(std::llround(deg * kCountsPerDegree), -2147483647LL, 2147483647LL));
  };
  rig.stand().SetTargetCounts(0, counts(alpha_deg));
  rig.stand().SetTargetCounts(1, counts(beta_deg));
  return ApplyWriteLocked(reg::kCommand, commands::kMove);
}

std::pair<double, double> Simulator::Impl::Encoders() {
  std::lock_guard<std::mutex> l(mu);
  const int32_t a = rig.stand().ReadEncoderCounts(0), b = rig.stand().ReadEncoderCounts(1);
  return {a / kCountsPerDegree, b / kCountsPerDegree};
}

std::pair<uint16_t, uint16_t> Simulator::Impl::Status() {
  std::lock_guard<std::mutex> l(mu);
  return {rig.stand().StatusWord(), rig.stand().FaultCode()};
}

std::array<CommandPort::AxisState, 2> Simulator::Impl::Axes() {
  std::lock_guard<std::mutex> l(mu);
  std::array<AxisState, 2> a;
  for (int i = 0; i < 2; ++i) a[static_cast<size_t>(i)] = {rig.stand().AxisMoving(i), rig.stand().AxisInPosition(i)};
  return a;
}

std::pair<double, double> Simulator::Impl::Targets() {
  std::lock_guard<std::mutex> l(mu);
  return {rig.stand().TargetCounts(0) / kCountsPerDegree, rig.stand().TargetCounts(1) / kCountsPerDegree};
}

bool Simulator::Impl::RefuseMove() {
  std::lock_guard<std::mutex> l(mu);
  auto& knobs = rig.knobs();
  if (knobs[reg::kRefuseMoves] == 0) return false;
  --knobs[reg::kRefuseMoves];
  return true;
}

bool Simulator::Impl::RefuseConnections(bool* pending) {
  std::lock_guard<std::mutex> l(mu);
  *pending = command_refuse_pending;
  if (command_refuse_pending) ++stats.forced_disconnects;
  command_refuse_pending = false;
  return Clock::now() < refuse_until;
}

bool Simulator::Impl::SleepFor(std::chrono::milliseconds d) {
  std::unique_lock<std::mutex> l(stop_mu);
  return !stop_cv.wait_for(l, d, [this] { return stop.load(); });
}

// ---------------------------------------------------------------- physics

void Simulator::Impl::RefuseConnectionsLocked(uint16_t ms) {
  if (ms > 0) {
    refuse_until = Clock::now() + std::chrono::milliseconds(ms);
    (CommandServed() ? command_refuse_pending : refuse_pending) = true;
  } else {
    refuse_until = Clock::time_point{};
  }
}

void Simulator::Impl::OwnerFaultLocked(const OwnerFault& f) {
  if (f.reg == reg::kDisconnectMs)
    RefuseConnectionsLocked(f.value);
  else if (f.reg == -3)
    RefuseConnectionsLocked(f.value);  // a restarting controller (the rig restarted the stand)
  else if (f.reg == -1)
    pending_gone_ms = std::max(pending_gone_ms, f.value);
  // 100–103 are read where used (Serve).
}

std::string Simulator::Impl::BlockLinkPath(size_t block) const {
  return block_link_dir + (block == 0 ? std::string("/block") : "/block-" + std::to_string(block));
}

std::string Simulator::Impl::LinkBlockPath(size_t block) {
  const std::string link = BlockLinkPath(block);
  const std::string& target = block_lines[block]->pty.slave_path();
  ::unlink(link.c_str());
  if (::symlink(target.c_str(), link.c_str()) != 0)
    return "cannot link " + link + " -> " + target + ": " + std::strerror(errno);
  return "";
}

// block_port_gone_ms: every block's port goes (one fixture, one harness).
void Simulator::Impl::BlockPortGone(uint16_t ms) {
  if (block_link_dir.empty()) return;
  if (!block_gone) {
    for (size_t i = 0; i < block_lines.size(); ++i) {
      ::unlink(BlockLinkPath(i).c_str());
      block_lines[i]->pty.Close();  // the reader's fd hangs up (EIO / POLLHUP)
    }
    block_gone = true;
    spdlog::warn("standsim: block port gone for {} ms", ms);
  }
  block_back_at = std::max(block_back_at, Clock::now() + std::chrono::milliseconds(ms));
}

void Simulator::Impl::BlockPortBackIfDue() {
  if (!block_gone || Clock::now() < block_back_at) return;
  for (size_t i = 0; i < block_lines.size(); ++i) {
    Pty& pty = block_lines[i]->pty;
    if (pty.master() >= 0) continue;  // reopened on an earlier try (a later block's pty failed then)
    if (auto e = pty.Open(115200); !e.empty()) {
      spdlog::warn("standsim: block pty: {}", e);
      return;
    }
    if (auto e = LinkBlockPath(i); !e.empty()) spdlog::warn("standsim: {}", e);
  }
  block_gone = false;
  spdlog::warn("standsim: block port back at {}", block_lines[0]->pty.slave_path());
}

void Simulator::Impl::WriteBlockLine(size_t block, const std::vector<uint8_t>& out, uint64_t steps,
                                     Clock::time_point* next_loss_warning) {
  // The line discipline counts as full within a frame or two of its 4 KiB.
  constexpr size_t kFrameSlack = 512;
  constexpr size_t kRealPortFlipBytes = 640 * 1024;
  constexpr auto kReaderStopped = std::chrono::milliseconds(20);
  BlockLine& line = *block_lines[block];
  std::vector<uint8_t>& line_backlog = line.backlog;
  if (block_gone) {
    line_backlog.clear();  // nobody can receive them
    return;
  }
  line_backlog.insert(line_backlog.end(), out.begin(), out.end());
  if (line_backlog.empty()) return;
  const size_t n = line.pty.WriteSome(line_backlog.data(), line_backlog.size());
  line_backlog.erase(line_backlog.begin(), line_backlog.begin() + long(n));
  // A pty refuses bytes when its 8 KiB flip buffer is full: because its
  // reader stopped (the line discipline's 4 KiB are full: a real port
  // overflows too, and the bytes are lost), or because the kernel's
  // worker that moves them on has not run yet on a loaded host (a real
  // port's flip buffer holds 640 KiB: nothing is lost there). In the
  // second case the bytes wait here, up to a real port's flip buffer.
  // The line discipline full for longer than a reading reader takes to
  // empty it is a stopped reader (just after the worker ran it is full
  // for a moment).
  const bool ldisc_full = line.pty.SlaveQueued() + kFrameSlack >= Pty::kLineDisciplineBytes;
  const auto now = Clock::now();
  if (!ldisc_full || line_backlog.empty())
    line.ldisc_full_since.reset();
  else if (!line.ldisc_full_since)
    line.ldisc_full_since = now;
  const bool reader_stopped = line.ldisc_full_since && now - *line.ldisc_full_since > kReaderStopped;
  if (!line_backlog.empty() && (reader_stopped || line_backlog.size() > kRealPortFlipBytes)) {
    uint64_t total = 0;
    {
      std::lock_guard<std::mutex> l(mu);
      total = stats.block_bytes_lost += line_backlog.size();
      stats.block_bytes_lost_by_block.resize(block_lines.size());
      stats.block_bytes_lost_by_block[block] += line_backlog.size();
    }
    // Which side fell behind: a batch of many steps is the simulator's
    // own lag; a batch of one or two, a reader that stopped reading.
    if (Clock::now() >= *next_loss_warning) {
      const std::string whose = block_lines.size() == 1 ? "the block's" : "block " + std::to_string(block) + "'s";
      spdlog::warn("standsim: {} line is full (its reader stopped): {} bytes ({} physics steps) lost, {} so far", whose,
                   line_backlog.size(), steps, total);
      *next_loss_warning = Clock::now() + std::chrono::seconds(5);
    }
    line_backlog.clear();
    line.ldisc_full_since.reset();
  }
}

void Simulator::Impl::PhysicsLoop() {
  const double dt = o.physics_step_s;
  const auto start = Clock::now();
  std::vector<std::vector<uint8_t>> outs(block_lines.size());
  Clock::time_point next_loss_warning{};
  while (!stop) {
    const double wall = std::chrono::duration<double>(Clock::now() - start).count();
    const auto target_steps = static_cast<uint64_t>(wall * o.time_scale / dt);
    for (auto& out : outs) out.clear();
    uint16_t gone_ms = 0;
    uint64_t steps = 0;
    {
      std::lock_guard<std::mutex> l(mu);
      // Bounded batch so the server thread is never locked out for long.
      steps = rig.AdvanceTo(rig.StepTime(target_steps), outs, 5000);
      gone_ms = pending_gone_ms;
      pending_gone_ms = 0;
    }
    if (gone_ms) BlockPortGone(gone_ms);
    BlockPortBackIfDue();
    for (size_t i = 0; i < block_lines.size(); ++i) WriteBlockLine(i, outs[i], steps, &next_loss_warning);
    bool behind;
    {
      std::lock_guard<std::mutex> l(mu);
      behind = rig.steps() < target_steps;
    }
    if (!behind)
      SleepFor(std::chrono::milliseconds(1));
    else if (physics_realtime)
      std::this_thread::sleep_for(std::chrono::microseconds(200));  // catching up, but never holding a core
  }
}

// ---------------------------------------------------------------- registers

void Simulator::Impl::FillMappingLocked() {
  uint16_t* r = map->tab_registers;
  Stand& stand = rig.stand();
  const BlockStream& stream = rig.stream();
  const double t = rig.time_s();
  r[reg::kCommand] = last_command;
  r[reg::kStatus] = stand.StatusWord();
  for (int i = 0; i < 2; ++i) {
    const int32_t tc = stand.TargetCounts(i);
    r[reg::kAlphaTarget + 2 * i] = Hi(tc);
    r[reg::kAlphaTarget + 2 * i + 1] = Lo(tc);
  }
  const int32_t a = stand.ReadEncoderCounts(0), b = stand.ReadEncoderCounts(1);
  r[reg::kAlphaActual] = Hi(a);
  r[reg::kAlphaActual + 1] = Lo(a);
  r[reg::kBetaActual] = Hi(b);
  r[reg::kBetaActual + 1] = Lo(b);
  r[reg::kFaultCode] = stand.FaultCode();
  r[reg::kAlphaSpeed] = static_cast<uint16_t>(std::lround(o.stand.speed_deg_s[0] * 100));
  r[reg::kBetaSpeed] = static_cast<uint16_t>(std::lround(o.stand.speed_deg_s[1] * 100));
  r[reg::kAlphaAccel] = static_cast<uint16_t>(std::lround(o.stand.accel_deg_s2[0] * 100));
  r[reg::kBetaAccel] = static_cast<uint16_t>(std::lround(o.stand.accel_deg_s2[1] * 100));
  for (int i = reg::kLastStandard + 1; i < reg::kFirstSim; ++i) r[i] = 0;
  for (int i = reg::kFirstSim; i <= reg::kLastSim; ++i) r[i] = rig.knobs()[i];
  const auto now = Clock::now();
  r[reg::kDisconnectMs] =
      refuse_until > now
          ? static_cast<uint16_t>(std::min<long>(
                65535, std::chrono::duration_cast<std::chrono::milliseconds>(refuse_until - now).count() + 1))
          : 0;
  r[reg::kDropFrames] = static_cast<uint16_t>(std::min<uint32_t>(65535, stream.DropRemaining()));
  r[reg::kCorruptFrames] = static_cast<uint16_t>(std::min<uint32_t>(65535, stream.CorruptRemaining()));
  r[reg::kFreezeMs] = static_cast<uint16_t>(std::min(65535.0, std::ceil(stream.FreezeRemainingMs(t))));
  const auto ms = static_cast<uint32_t>(static_cast<uint64_t>(std::floor(t * 1000.0 + 1e-6)));
  r[reg::kSimTimeMs] = static_cast<uint16_t>(ms >> 16);
  r[reg::kSimTimeMs + 1] = static_cast<uint16_t>(ms & 0xFFFF);
}

std::string Simulator::Impl::ApplyWriteLocked(int addr, uint16_t v) {
  if (addr == reg::kCommand) {
    last_command = v;
    std::string why = rig.stand().Command(v);
    if (!why.empty()) {
      stats.last_rejection = why;
      spdlog::warn("standsim: command {} rejected: {}", v, why);
    }
    return why;
  }
  if (addr >= reg::kAlphaTarget && addr <= reg::kBetaTarget + 1) {
    const int axis = (addr - reg::kAlphaTarget) / 2;
    const int32_t old = rig.stand().TargetCounts(axis);
    const bool high = (addr - reg::kAlphaTarget) % 2 == 0;
    rig.stand().SetTargetCounts(axis, high ? Join(v, Lo(old)) : Join(Hi(old), v));
    return "";
  }
  rig.ApplyKnob(addr, v);
  return "";
}

bool Simulator::Impl::ConsumeCorrupt() {
  std::lock_guard<std::mutex> l(mu);
  if (corrupt_queue.empty()) return false;
  const bool c = corrupt_queue.front();
  corrupt_queue.pop_front();
  if (c) ++stats.crc_corrupted;
  return c;
}

void Simulator::Impl::Serve(modbus_t* c, const uint8_t* q, int len, bool tcp) {
  const int hl = modbus_get_header_length(c);
  bool inject_exception = false, corrupt = false;
  uint16_t delay_ms;
  {
    std::lock_guard<std::mutex> l(mu);
    ++stats.requests;
    auto& knobs = rig.knobs();
    // With a command set served, Modbus is the control port: never faulted
    // (the request knobs act on the command-set server).
    const bool faulted = !CommandServed();
    if (faulted && knobs[reg::kDropRequests] > 0) {
      --knobs[reg::kDropRequests];
      ++stats.dropped;
      return;
    }
    if (faulted && knobs[reg::kExceptionReplies] > 0) {
      --knobs[reg::kExceptionReplies];
      inject_exception = true;
    }
    if (faulted && !tcp && knobs[reg::kCorruptCrc] > 0) {  // decided before this request's own writes
      --knobs[reg::kCorruptCrc];
      corrupt = true;
    }
    delay_ms = faulted ? knobs[reg::kResponseDelayMs] : 0;
  }
  if (delay_ms > 0 && !SleepFor(std::chrono::milliseconds(delay_ms))) return;

  std::lock_guard<std::mutex> l(mu);
  auto exception = [&](int code) {
    if (!tcp && q[0] != 0) corrupt_queue.push_back(corrupt);  // no reply to a broadcast
    modbus_reply_exception(c, q, static_cast<unsigned>(code));
    ++stats.exceptions;
  };
  auto reply = [&] {
    FillMappingLocked();
    if (!tcp && q[0] != 0) corrupt_queue.push_back(corrupt);
    if (modbus_reply(c, q, len, map) > 0) ++stats.replies;
  };
  if (tcp) {
    const int unit = q[6];
    if (unit != o.modbus.unit_id && unit != 0xFF && unit != 0) return exception(MODBUS_EXCEPTION_GATEWAY_TARGET);
  }
  if (inject_exception) return exception(MODBUS_EXCEPTION_SLAVE_OR_SERVER_FAILURE);
  if (len < hl + 5) return exception(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
  const int fn = q[hl];
  const int addr = Get16(q + hl + 1);
  std::vector<std::pair<int, uint16_t>> writes;
  switch (fn) {
    case MODBUS_FC_READ_HOLDING_REGISTERS: {
      const int count = Get16(q + hl + 3);
      if (count < 1 || count > MODBUS_MAX_READ_REGISTERS) return exception(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      for (int a = addr; a < addr + count; ++a)
        if (!reg::Readable(a)) return exception(MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS);
      return reply();
    }
    case MODBUS_FC_WRITE_SINGLE_REGISTER:
      writes.emplace_back(addr, Get16(q + hl + 3));
      break;
    case MODBUS_FC_WRITE_MULTIPLE_REGISTERS: {
      const int count = Get16(q + hl + 3);
      if (count < 1 || count > MODBUS_MAX_WRITE_REGISTERS || len < hl + 6 + 2 * count)
        return exception(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      for (int i = 0; i < count; ++i) writes.emplace_back(addr + i, Get16(q + hl + 6 + 2 * i));
      break;
    }
    default:
      return exception(MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
  }
  for (const auto& w : writes)
    if (!reg::Writable(w.first)) return exception(MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS);
  // Targets and knobs first, the command last (one 0x10 request may carry all).
  std::string rejected;
  for (const auto& w : writes)
    if (w.first != reg::kCommand) ApplyWriteLocked(w.first, w.second);
  for (const auto& w : writes)
    if (w.first == reg::kCommand) rejected = ApplyWriteLocked(w.first, w.second);
  if (!rejected.empty()) return exception(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
  reply();
}

// ---------------------------------------------------------------- TCP

std::string Simulator::Impl::OpenTcp(int port, int* bound_port) {
  ctx = modbus_new_tcp("127.0.0.1", port);
  if (!ctx) return std::string("modbus_new_tcp failed: ") + modbus_strerror(errno);
  listen_fd = modbus_tcp_listen(ctx, 16);
  if (listen_fd < 0) {
    std::string e = "cannot listen on 127.0.0.1:" + std::to_string(port) + ": " + modbus_strerror(errno);
    modbus_free(ctx);
    ctx = nullptr;
    return e;
  }
  fcntl(listen_fd, F_SETFD, FD_CLOEXEC);
  sockaddr_in a{};
  socklen_t al = sizeof a;
  if (getsockname(listen_fd, reinterpret_cast<sockaddr*>(&a), &al) != 0)
    return std::string("getsockname failed: ") + std::strerror(errno);
  *bound_port = ntohs(a.sin_port);
  return "";
}

void Simulator::Impl::CloseTcp() {
  // The listener first: a client that sees its connection closed must find
  // new connections refused, not queued on a listener about to close (they
  // would then be reset mid-handshake, which looks like a timeout).
  if (listen_fd >= 0) close(listen_fd);
  listen_fd = -1;
  for (int fd : clients) close(fd);
  clients.clear();
  if (ctx) modbus_free(ctx);
  ctx = nullptr;
}

void Simulator::Impl::TcpLoop() {
  std::vector<uint8_t> q(MODBUS_TCP_MAX_ADU_LENGTH);
  while (!stop) {
    // Knob 104: drop every connection and refuse new ones for a while.
    bool refuse;
    Clock::time_point until;
    {
      std::lock_guard<std::mutex> l(mu);
      until = refuse_until;
      refuse = !CommandServed() && (refuse_pending || Clock::now() < refuse_until);
      if (refuse_pending) ++stats.forced_disconnects;
      refuse_pending = false;
    }
    if (refuse) {
      if (listen_fd >= 0 || !clients.empty()) CloseTcp();
      while (!stop && Clock::now() < until) SleepFor(std::chrono::milliseconds(5));
      continue;
    }
    if (listen_fd < 0) {
      int bound = 0;
      const std::string err = OpenTcp(ep.tcp_port, &bound);
      if (!err.empty()) {
        spdlog::warn("standsim: re-listen failed ({}), retrying", err);
        SleepFor(std::chrono::milliseconds(20));
        continue;
      }
    }
    std::vector<pollfd> fds;
    fds.push_back({listen_fd, POLLIN, 0});
    for (int fd : clients) fds.push_back({fd, POLLIN, 0});
    const int rc = poll(fds.data(), fds.size(), 50);
    if (rc <= 0) continue;
    if (fds[0].revents & POLLIN) {
      const int fd = accept(listen_fd, nullptr, nullptr);
      if (fd >= 0) {
        fcntl(fd, F_SETFD, FD_CLOEXEC);
        clients.push_back(fd);
        std::lock_guard<std::mutex> l(mu);
        ++stats.connections;
      }
    }
    std::vector<int> closed;
    for (size_t i = 1; i < fds.size(); ++i) {
      if (!(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      modbus_set_socket(ctx, fds[i].fd);
      const int n = modbus_receive(ctx, q.data());
      if (n < 0) {
        closed.push_back(fds[i].fd);  // peer closed or broken request
        continue;
      }
      if (n == 0) continue;
      Serve(ctx, q.data(), n, true);
    }
    for (int fd : closed) {
      close(fd);
      clients.erase(std::remove(clients.begin(), clients.end(), fd), clients.end());
    }
  }
}

// ---------------------------------------------------------------- RTU

void Simulator::Impl::RtuLoop() {
  std::vector<uint8_t> q(MODBUS_RTU_MAX_ADU_LENGTH);
  while (!stop) {
    const int n = modbus_receive(ctx, q.data());
    if (n < 0) {
      if (errno != ETIMEDOUT) modbus_flush(ctx);  // bad CRC, garbage: wait for the next frame
      continue;
    }
    if (n == 0) continue;  // for another slave id
    Serve(ctx, q.data(), n, false);
  }
}

// ---------------------------------------------------------------- lifecycle

std::string Simulator::Impl::Start() {
  if (started) return "already started";
  if (standcal::Status s = o.Validate(); !s) return s.error().message;  // Impl::Status() hides the type
  map = modbus_mapping_new(0, 0, reg::kMapSize, 0);
  if (!map) return "modbus_mapping_new failed";
  {
    std::lock_guard<std::mutex> l(mu);
    rig.ApplyStartFaults();
    refuse_pending = false;  // refusing from the start: the listener is closed below
    command_refuse_pending = false;
  }
  ep.transport = o.modbus.transport;
  block_lines.clear();
  ep.block_paths.clear();
  for (size_t i = 0; i < o.BlockCount(); ++i) {
    block_lines.push_back(std::make_unique<BlockLine>());
    if (auto e = block_lines[i]->pty.Open(115200); !e.empty())
      return (i == 0 ? std::string("block pty: ") : "block " + std::to_string(i) + " pty: ") + e;
    ep.block_paths.push_back(block_lines[i]->pty.slave_path());
  }
  if (o.faults.NeedsStableBlockPath()) {
    // The port must come back at the same path: publish a symlink (like
    // /dev/serial/by-id/…) and re-point it at the new pty.
    char dir[] = "/tmp/standsim-XXXXXX";
    if (!::mkdtemp(dir)) return std::string("mkdtemp: ") + std::strerror(errno);
    block_link_dir = dir;
    for (size_t i = 0; i < block_lines.size(); ++i) {
      if (auto e = LinkBlockPath(i); !e.empty()) return e;
      ep.block_paths[i] = BlockLinkPath(i);
    }
  }
  ep.block_path = ep.block_paths[0];
  if (o.modbus.transport == Transport::kTcp) {
    if (auto e = OpenTcp(o.modbus.port, &ep.tcp_port); !e.empty()) return e;
    if (o.faults.disconnect_ms && !CommandServed())
      CloseTcp();  // refuse from the start (the port stays reserved in ep)
  } else {
    if (auto e = rtu_server_pty.Open(o.modbus.baud); !e.empty()) return "rtu pty: " + e;
    if (auto e = rtu_client_pty.Open(o.modbus.baud); !e.empty()) return "rtu pty: " + e;
    ep.rtu_path = rtu_client_pty.slave_path();
    ctx = modbus_new_rtu(rtu_server_pty.slave_path().c_str(), o.modbus.baud, 'N', 8, 1);
    if (!ctx) return std::string("modbus_new_rtu failed: ") + modbus_strerror(errno);
    modbus_set_slave(ctx, o.modbus.unit_id);
    if (modbus_connect(ctx) != 0) return "cannot open " + rtu_server_pty.slave_path() + ": " + modbus_strerror(errno);
    modbus_set_indication_timeout(ctx, 0, 100000);
    // 3.5 characters of 11 bits, at least 1 ms (a pty has no real timing).
    const double gap = std::max(0.001, 3.5 * 11.0 / o.modbus.baud);
    relay = std::make_unique<PtyRelay>(rtu_server_pty, rtu_client_pty, gap, [this] { return ConsumeCorrupt(); });
    relay->Start();
  }
  if (CommandServed()) {
    command_server = std::make_unique<CommandServer>(o.command, *this);
    if (auto e = command_server->Start(); !e.empty()) return e;
    ep.Parse(command_server->EndpointLine());
  }
  stop = false;
  started = true;
  physics_thread = std::thread([this] { PhysicsLoop(); });
  // In real time a block never pauses: where permitted (root, RLIMIT_RTPRIO)
  // the physics thread runs at real-time priority so a loaded host does not
  // make the simulated block stop and then burst more than a pty holds. Not
  // when faster than real time, where one step's work may not fit its period.
  if (o.time_scale <= 2) {
    sched_param p{};
    p.sched_priority = sched_get_priority_min(SCHED_FIFO) + 5;
    physics_realtime = pthread_setschedparam(physics_thread.native_handle(), SCHED_FIFO, &p) == 0;
  }
  server_thread = std::thread([this] { o.modbus.transport == Transport::kTcp ? TcpLoop() : RtuLoop(); });
  return "";
}

void Simulator::Impl::Stop() {
  {
    std::lock_guard<std::mutex> l(stop_mu);
    stop = true;
  }
  stop_cv.notify_all();
  if (physics_thread.joinable()) physics_thread.join();
  if (server_thread.joinable()) server_thread.join();
  if (command_server) command_server->Stop();
  if (relay) relay->Stop();
  relay.reset();
  if (o.modbus.transport == Transport::kTcp) {
    CloseTcp();
  } else if (ctx) {
    modbus_close(ctx);
    modbus_free(ctx);
    ctx = nullptr;
  }
  if (map) modbus_mapping_free(map);
  map = nullptr;
  for (size_t i = 0; i < block_lines.size(); ++i) {
    block_lines[i]->pty.Close();
    if (!block_link_dir.empty()) ::unlink(BlockLinkPath(i).c_str());
  }
  if (!block_link_dir.empty()) {
    ::rmdir(block_link_dir.c_str());
    block_link_dir.clear();
  }
  rtu_server_pty.Close();
  rtu_client_pty.Close();
  started = false;
}

Simulator::Simulator(SimOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Simulator::~Simulator() { impl_->Stop(); }
Status Simulator::Start() {
  const std::string e = impl_->Start();
  if (e.empty()) return OkStatus();
  return MakeError(Error::Code::kIo, e);
}
void Simulator::Stop() { impl_->Stop(); }
const Endpoints& Simulator::endpoints() const { return impl_->ep; }
const SimOptions& Simulator::options() const { return impl_->o; }
const Truth& Simulator::truth(size_t block) const { return impl_->rig.truth(block); }
size_t Simulator::BlockCount() const { return impl_->rig.BlockCount(); }

SimSnapshot Simulator::Snapshot() const {
  std::lock_guard<std::mutex> l(impl_->mu);
  SimSnapshot s;
  const Rig& rig = impl_->rig;
  s.sim_time_s = rig.time_s();
  s.alpha_encoder_deg = rig.stand().EncoderTrueDeg(0);
  s.beta_encoder_deg = rig.stand().EncoderTrueDeg(1);
  s.alpha_velocity_deg_s = rig.stand().axis(0).velocity();
  s.beta_velocity_deg_s = rig.stand().axis(1).velocity();
  s.status = rig.stand().StatusWord();
  s.fault_code = rig.stand().FaultCode();
  s.block_counter = rig.stream().counter();
  s.block = rig.stream().stats();
  for (size_t i = 0; i < rig.BlockCount(); ++i) {
    s.block_counters.push_back(rig.stream(i).counter());
    s.blocks.push_back(rig.stream(i).stats());
  }
  s.server = impl_->stats;
  if (impl_->command_server) s.command = impl_->command_server->Stats();
  return s;
}

}  // namespace standcal::sim
