#pragma once
// Test helpers for test_sim (header-only, tests only): a libmodbus client, a
// pty reader feeding the drivers' FrameParser, polling with deadlines, and a
// child standsim process (the project's launcher). Nothing here fakes a protocol: every byte goes
// through a real socket or pty.
#include <fcntl.h>
#include <modbus/modbus.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "standcal/drivers/block_frame.hpp"
#include "standcal/sim/standsim_process.hpp"

namespace simtest {

using Clock = std::chrono::steady_clock;

// Polls `pred` until it is true or `timeout` passes; returns the last value.
inline bool WaitUntil(const std::function<bool()>& pred, std::chrono::milliseconds timeout,
                      std::chrono::milliseconds interval = std::chrono::milliseconds(2)) {
  const auto deadline = Clock::now() + timeout;
  while (true) {
    if (pred()) return true;
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(interval);  // polling interval, not synchronisation
  }
}

class ModbusClient {
 public:
  static ModbusClient Tcp(int port, int unit = 1) {
    ModbusClient c(modbus_new_tcp("127.0.0.1", port));
    modbus_set_slave(c.ctx_, unit);
    return c;
  }
  static ModbusClient Rtu(const std::string& path, int unit = 1) {
    ModbusClient c(modbus_new_rtu(path.c_str(), 115200, 'N', 8, 1));
    modbus_set_slave(c.ctx_, unit);
    return c;
  }
  ModbusClient(ModbusClient&& o) noexcept : ctx_(o.ctx_), connected_(o.connected_) { o.ctx_ = nullptr; }
  ~ModbusClient() {
    if (ctx_) {
      if (connected_) modbus_close(ctx_);
      modbus_free(ctx_);
    }
  }
  bool Connect() {
    if (connected_) modbus_close(ctx_);
    connected_ = modbus_connect(ctx_) == 0;
    return connected_;
  }
  void Close() {
    if (connected_) modbus_close(ctx_);
    connected_ = false;
  }
  void SetTimeout(double s) {
    modbus_set_response_timeout(ctx_, static_cast<uint32_t>(s),
                                static_cast<uint32_t>((s - static_cast<uint32_t>(s)) * 1e6));
  }
  // Returns false on error (errno set by libmodbus).
  bool Read(int addr, int count, std::vector<uint16_t>& out) {
    out.assign(count, 0);
    return modbus_read_registers(ctx_, addr, count, out.data()) == count;
  }
  uint16_t Read1(int addr) {
    std::vector<uint16_t> v;
    if (!Read(addr, 1, v)) throw std::runtime_error(std::string("read failed: ") + modbus_strerror(errno));
    return v[0];
  }
  int32_t ReadInt32(int addr) {
    std::vector<uint16_t> v;
    if (!Read(addr, 2, v)) throw std::runtime_error(std::string("read failed: ") + modbus_strerror(errno));
    return static_cast<int32_t>(static_cast<uint32_t>(v[0]) << 16 | v[1]);
  }
  uint32_t SimTimeMs() { return static_cast<uint32_t>(ReadInt32(120)); }
  bool Write1(int addr, uint16_t v) { return modbus_write_register(ctx_, addr, v) == 1; }
  bool Write(int addr, const std::vector<uint16_t>& v) {
    return modbus_write_registers(ctx_, addr, static_cast<int>(v.size()), v.data()) == static_cast<int>(v.size());
  }
  bool WriteTargets(int32_t a, int32_t b) {
    const auto ua = static_cast<uint32_t>(a), ub = static_cast<uint32_t>(b);
    return Write(2, {static_cast<uint16_t>(ua >> 16), static_cast<uint16_t>(ua), static_cast<uint16_t>(ub >> 16),
                     static_cast<uint16_t>(ub)});
  }
  modbus_t* ctx() { return ctx_; }

 private:
  explicit ModbusClient(modbus_t* c) : ctx_(c) {
    if (!ctx_) throw std::runtime_error("modbus_new failed");
    modbus_set_response_timeout(ctx_, 2, 0);
  }
  modbus_t* ctx_;
  bool connected_ = false;
};

// Reads the block's pty without blocking and feeds the drivers' FrameParser.
class BlockReader {
 public:
  explicit BlockReader(const std::string& path) {
    fd_ = open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (fd_ < 0) throw std::runtime_error("cannot open " + path);
    termios t{};
    tcgetattr(fd_, &t);
    cfmakeraw(&t);
    tcsetattr(fd_, TCSANOW, &t);
    tcflush(fd_, TCIFLUSH);
  }
  ~BlockReader() {
    if (fd_ >= 0) close(fd_);
  }
  // Reads what arrived (waiting at most `wait` for the first byte).
  size_t Pump(std::chrono::milliseconds wait = std::chrono::milliseconds(5)) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(wait.count())) <= 0) return 0;
    uint8_t buf[8192];
    size_t total = 0;
    while (true) {
      const ssize_t n = read(fd_, buf, sizeof buf);
      if (n <= 0) break;
      total += static_cast<size_t>(n);
      std::vector<standcal::drivers::RawFrame> got;
      parser_.Feed(buf, static_cast<size_t>(n), got);
      frames_.insert(frames_.end(), got.begin(), got.end());
    }
    return total;
  }
  std::vector<standcal::drivers::RawFrame>& frames() { return frames_; }
  const standcal::drivers::ParserStats& stats() const { return parser_.stats(); }

 private:
  int fd_ = -1;
  standcal::drivers::FrameParser parser_;
  std::vector<standcal::drivers::RawFrame> frames_;
};

// Runs a shell command; returns its stdout (and the exit status in *status).
inline std::string Run(const std::string& cmd, int* status = nullptr) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int st = pclose(p);
  if (status) *status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

// A child standsim, started by the project's one launcher
// (sim::StandsimProcess); stopped with SIGTERM on destruction.
class StandsimProcess {
 public:
  // args[0] is the program.
  explicit StandsimProcess(std::vector<std::string> args) {
    const std::string program = args.front();
    args.erase(args.begin());
    started_ = process_.Start(program, args, 10).ok();
  }
  ~StandsimProcess() { Terminate(); }
  // Sends `sig` (SIGTERM) and waits; returns the exit status (or -1).
  int Terminate(int sig = SIGTERM) {
    if (process_.running()) exit_status_ = process_.Stop(sig);
    return exit_status_;
  }
  const std::vector<std::string>& lines() const { return process_.lines(); }
  int TcpPort() const {
    return started_ && process_.endpoints().transport == standcal::sim::Transport::kTcp ? process_.endpoints().tcp_port
                                                                                        : -1;
  }
  std::string BlockPath() const { return process_.endpoints().block_path; }
  // Every block's pty (several with `blocks:`), the first block's first.
  std::vector<std::string> BlockPaths() const { return process_.endpoints().BlockPaths(); }

 private:
  standcal::sim::StandsimProcess process_;
  bool started_ = false;
  int exit_status_ = -1;
};

}  // namespace simtest
