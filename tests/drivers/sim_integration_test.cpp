// Integration tests of the drivers against the simulator (standsim) over the
// real wire protocols: Modbus TCP on loopback, Modbus RTU and the block stream
// on the simulator's pseudo-terminals. Faults are injected with the simulator's
// knob registers (100-139, docs/protocols.md) over Modbus.
#include <catch2/catch.hpp>

#ifndef STANDSIM_PATH
#error "test_drivers needs the standsim target (STANDSIM_PATH): its integration tests must run, not pass unrun"
#endif

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <functional>
#include <future>
#include <string>
#include <thread>
#include <vector>

#include "drivers_test_util.hpp"
#include "standcal/drivers/modbus_turntable.hpp"
#include "standcal/drivers/serial_block.hpp"
#include "standcal/sim/standsim_process.hpp"

using namespace standcal;
using namespace standcal::drivers;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using drivertest::MoveAndCheck;
using drivertest::RequireOk;
using drivertest::SimProcess;
using drivertest::WaitFor;

namespace {

// Simulator knob registers (docs/protocols.md, "Simulator-only registers").
constexpr uint16_t kKnobDelayMs = 100, kKnobDrop = 101, kKnobException = 102, kKnobCorruptCrc = 103,
                   kKnobDisconnectMs = 104, kKnobStallMdeg = 105, kKnobStallAxis = 106, kKnobEstop = 107,
                   kKnobDriveFault = 108, kKnobGarbage = 111, kKnobDropFrames = 112, kSimTime = 120;

TurntableOptions TcpOptions(const SimProcess& sim) {
  TurntableOptions o;
  o.transport = ModbusTransport::kTcp;
  o.tcp.host = sim.tcp_host;
  o.tcp.port = sim.tcp_port;
  o.tcp.unit_id = 1;
  o.response_timeout_s = 0.5;  // the simulator answers at once; keeps fault tests short
  o.byte_timeout_s = 0.2;
  o.poll_interval_ms = 10;
  o.move_timeout_s = 20;
  o.reconnect = {50, 400, 8};
  return o;
}

TurntableOptions RtuOptions(const SimProcess& sim) {
  TurntableOptions o = TcpOptions(sim);
  o.transport = ModbusTransport::kRtu;
  o.rtu.device = sim.rtu_device;
  return o;
}

double SimTimeS(ModbusTurntable& tt) {
  auto r = tt.ReadRegisters(kSimTime, 2);
  REQUIRE(r.ok());
  return ((static_cast<uint32_t>((*r)[0]) << 16) | (*r)[1]) / 1000.0;
}

void BasicMoves(ModbusTurntable& tt) {
  RequireOk(tt.Connect());
  auto st = tt.ReadStatus();
  RequireOk(st);
  CHECK_FALSE(st->fault);
  CHECK_FALSE(st->estop);
  RequireOk(tt.Enable());
  st = tt.ReadStatus();
  RequireOk(st);
  CHECK(st->enabled);
  for (AnglePair t : {AnglePair{10, 20}, AnglePair{90, 180}, AnglePair{359.5, 0.25}, AnglePair{360, 360},
                      AnglePair{0, 0}, AnglePair{45.1234, 270.5}})
    MoveAndCheck(tt, t, tt.options());
  const auto before = Clock::now();
  auto a = tt.ReadAngles();
  RequireOk(a);
  CHECK(a->time >= before);
  CHECK(a->time <= Clock::now());
  auto stats = tt.Stats();
  CHECK(stats.reads_ok > 10);
  CHECK(stats.writes_ok >= 12);  // targets + command per move
  CHECK(stats.errors == 0);
  CHECK(stats.max_latency_ms >= stats.last_latency_ms);
}

const char* kTcpSim = "time_scale: 20\nseed: 1\nmodbus: {transport: tcp, port: 0}\n";
const char* kRtuSim = "time_scale: 20\nseed: 1\nmodbus: {transport: rtu}\n";

}  // namespace

TEST_CASE("sim TCP: enable, moves incl. 0/360 reached within the deadband, angles, status", "[sim][tcp]") {
  SimProcess sim(kTcpSim);
  REQUIRE(sim.tcp_port > 0);
  ModbusTurntable tt(TcpOptions(sim));
  CHECK(tt.Describe() == "modbus-tcp 127.0.0.1:" + std::to_string(sim.tcp_port) + " unit 1");
  BasicMoves(tt);
}

TEST_CASE("sim TCP: a move is seen moving, then in position", "[sim][tcp]") {
  SimProcess sim(kTcpSim);
  ModbusTurntable tt(TcpOptions(sim));
  ModbusTurntable watcher(TcpOptions(sim));
  RequireOk(tt.Connect());
  RequireOk(watcher.Connect());
  RequireOk(tt.Enable());
  auto move = std::async(std::launch::async, [&] { return tt.MoveTo({180, 90}); });
  bool saw_moving = WaitFor([&] {
    auto s = watcher.ReadStatus();
    return s.ok() && s->moving && !s->in_position;
  });
  auto r = move.get();
  RequireOk(r);
  CHECK(saw_moving);
  auto s = watcher.ReadStatus();
  RequireOk(s);
  CHECK(s->in_position);
  CHECK_FALSE(s->moving);
}

TEST_CASE("sim TCP: exception replies come back as values and the driver recovers", "[sim][tcp][faults]") {
  SimProcess sim(kTcpSim);
  ModbusTurntable tt(TcpOptions(sim));
  RequireOk(tt.Connect());
  RequireOk(tt.WriteRegister(kKnobException, 2));
  for (int i = 0; i < 2; ++i) {
    auto r = tt.ReadAngles();
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == Error::Code::kBusy);  // 0x04 server device failure: asked again later
    CHECK_THAT(r.error().message,
               Catch::Contains("exception reply") && Catch::Contains("failure") && Catch::Contains("127.0.0.1"));
  }
  RequireOk(tt.ReadAngles());
  auto st = tt.Stats();
  CHECK(st.errors == 2);
  CHECK_THAT(st.last_error, Catch::Contains("exception"));
  CHECK(st.reconnects == 0);  // an exception reply does not cost the connection
}

TEST_CASE("sim TCP: dropped replies are timeouts, the next request works", "[sim][tcp][faults]") {
  SimProcess sim(kTcpSim);
  auto opts = TcpOptions(sim);
  opts.response_timeout_s = 0.3;
  ModbusTurntable tt(opts);
  RequireOk(tt.Connect());
  RequireOk(tt.WriteRegister(kKnobDrop, 1));
  const auto t0 = Clock::now();
  auto r = tt.ReadStatus();
  const auto waited = Clock::now() - t0;
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == Error::Code::kTimeout);
  CHECK_THAT(r.error().message, Catch::Contains("no reply within 0.300 s"));
  CHECK(waited >= 250ms);
  CHECK(waited < 3s);
  RequireOk(tt.ReadStatus());
  RequireOk(tt.ReadAngles());
  CHECK(tt.Stats().errors == 1);
}

TEST_CASE("sim TCP: slow replies beyond the response timeout, then recovery", "[sim][tcp][faults]") {
  SimProcess sim(kTcpSim);
  auto opts = TcpOptions(sim);
  opts.response_timeout_s = 0.2;
  ModbusTurntable tt(opts);
  RequireOk(tt.Connect());
  RequireOk(tt.WriteRegister(kKnobDelayMs, 400));
  auto r = tt.ReadAngles();
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == Error::Code::kTimeout);
  // Clearing the knob needs a reply too: the stale late reply must not confuse us.
  Status cleared = MakeError(Error::Code::kInternal, "not tried");
  REQUIRE(WaitFor([&] { return (cleared = tt.WriteRegister(kKnobDelayMs, 0)).ok(); }, 10s));
  auto a = tt.ReadAngles();
  RequireOk(a);
  auto k = tt.ReadRegisters(kKnobDelayMs, 1);
  RequireOk(k);
  CHECK((*k)[0] == 0);
}

TEST_CASE("sim TCP: connection closed by the controller, reconnect with back-off", "[sim][tcp][faults]") {
  SimProcess sim(kTcpSim);
  ModbusTurntable tt(TcpOptions(sim));
  RequireOk(tt.Connect());
  RequireOk(tt.WriteRegister(kKnobDisconnectMs, 600));  // closes now, refuses for 600 ms
  std::vector<Error> errors;
  bool ok = WaitFor(
      [&] {
        auto r = tt.ReadAngles();
        if (!r.ok()) errors.push_back(r.error());
        return r.ok();
      },
      15s);
  REQUIRE(ok);
  REQUIRE_FALSE(errors.empty());  // the first request after the close cannot succeed
  for (const auto& e : errors) {
    CHECK((e.code == Error::Code::kIo || e.code == Error::Code::kNotConnected || e.code == Error::Code::kTimeout));
    CHECK_THAT(e.message, Catch::Contains("modbus-tcp 127.0.0.1"));
  }
  CHECK(tt.Stats().reconnects >= 1);
  RequireOk(tt.ReadStatus());
}

TEST_CASE("sim TCP: a stall is a missed target with the numbers, clearing it recovers", "[sim][tcp][faults]") {
  SimProcess sim(kTcpSim);
  auto opts = TcpOptions(sim);
  opts.retries = 2;
  ModbusTurntable tt(opts);
  RequireOk(tt.Connect());
  RequireOk(tt.Enable());
  RequireOk(tt.WriteRegister(kKnobStallAxis, 1));   // beta
  RequireOk(tt.WriteRegister(kKnobStallMdeg, 50));  // stops 0.05 deg short
  auto r = tt.MoveTo({30, 60});
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == Error::Code::kMissedTarget);
  CHECK_THAT(r.error().message, Catch::Contains("3 attempts") && Catch::Contains("target (30.0000, 60.0000)") &&
                                    Catch::Contains("deadband 0.0010") && Catch::Contains("actual"));
  auto a = tt.ReadAngles();
  RequireOk(a);
  CHECK(std::fabs(AngleErrorDeg(a->angles.beta_deg, 60)) > 0.01);
  RequireOk(tt.WriteRegister(kKnobStallMdeg, 0));
  auto st = tt.ReadStatus();
  RequireOk(st);
  if (st->fault) RequireOk(tt.ResetFault());  // a controller may flag the stall as a following error
  if (!st->enabled || st->fault) RequireOk(tt.Enable());
  MoveAndCheck(tt, {30, 60}, tt.options());
}

TEST_CASE("sim TCP: e-stop during a move is a device fault, reset recovers", "[sim][tcp][faults]") {
  SimProcess sim(kTcpSim);
  ModbusTurntable tt(TcpOptions(sim));
  ModbusTurntable other(TcpOptions(sim));
  RequireOk(tt.Connect());
  RequireOk(other.Connect());
  RequireOk(tt.Enable());
  auto move = std::async(std::launch::async, [&] { return tt.MoveTo({270, 200}); });
  REQUIRE(WaitFor([&] {
    auto s = other.ReadStatus();
    return s.ok() && s->moving;
  }));
  RequireOk(other.WriteRegister(kKnobEstop, 1));
  auto r = move.get();
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == Error::Code::kDeviceFault);
  CHECK_THAT(r.error().message, Catch::Contains("e-stop") && Catch::Contains("fault code 2"));
  auto st = tt.ReadStatus();
  RequireOk(st);
  CHECK(st->estop);
  // No move is accepted until reset.
  auto refused = tt.MoveTo({0, 0});
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().code == Error::Code::kDeviceFault);
  CHECK_THAT(refused.error().message, Catch::Contains("ResetFault"));
  RequireOk(other.WriteRegister(kKnobEstop, 0));
  RequireOk(tt.ResetFault());
  st = tt.ReadStatus();
  RequireOk(st);
  CHECK_FALSE(st->estop);
  CHECK_FALSE(st->fault);
  if (!st->enabled) RequireOk(tt.Enable());
  MoveAndCheck(tt, {270, 200}, tt.options());
}

TEST_CASE("sim TCP: drive fault bit is a device fault with its code", "[sim][tcp][faults]") {
  SimProcess sim(kTcpSim);
  ModbusTurntable tt(TcpOptions(sim));
  RequireOk(tt.Connect());
  RequireOk(tt.Enable());
  RequireOk(tt.WriteRegister(kKnobDriveFault, 1));
  auto st = tt.ReadStatus();
  RequireOk(st);
  CHECK(st->fault);
  CHECK(st->fault_code == 4);
  auto r = tt.MoveTo({5, 5});
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == Error::Code::kDeviceFault);
  CHECK_THAT(r.error().message, Catch::Contains("drive fault"));
  RequireOk(tt.WriteRegister(kKnobDriveFault, 0));
  RequireOk(tt.ResetFault());
  st = tt.ReadStatus();
  RequireOk(st);
  if (!st->enabled) RequireOk(tt.Enable());
  MoveAndCheck(tt, {5, 5}, tt.options());
}

TEST_CASE("sim TCP: the abort hook interrupts a long move and stops the axes", "[sim][tcp]") {
  SimProcess sim("time_scale: 1\nmodbus: {transport: tcp, port: 0}\n");  // real time: a long move
  ModbusTurntable tt(TcpOptions(sim));
  ModbusTurntable watcher(TcpOptions(sim));
  RequireOk(tt.Connect());
  RequireOk(watcher.Connect());
  RequireOk(tt.Enable());
  std::atomic<bool> abort{false};
  tt.SetAbortCheck([&] { return abort.load(); });
  auto move = std::async(std::launch::async, [&] { return tt.MoveTo({180, 180}); });
  REQUIRE(WaitFor([&] {
    auto s = watcher.ReadStatus();
    return s.ok() && s->moving;
  }));
  abort = true;
  auto r = move.get();
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == Error::Code::kCancelled);
  CHECK(WaitFor([&] {
    auto s = watcher.ReadStatus();
    return s.ok() && !s->moving;
  }));
  auto a = watcher.ReadAngles();
  RequireOk(a);
  CHECK(std::fabs(AngleErrorDeg(a->angles.alpha_deg, 180)) > 1.0);  // stopped well short
  CHECK(watcher.ReadRegisters(0, 1)->at(0) == 4);                   // the last command was stop
}

TEST_CASE("sim TCP: Stop() from another thread ends MoveTo with kCancelled", "[sim][tcp]") {
  SimProcess sim("time_scale: 1\nmodbus: {transport: tcp, port: 0}\n");
  ModbusTurntable tt(TcpOptions(sim));
  RequireOk(tt.Connect());
  RequireOk(tt.Enable());
  std::atomic<bool> started{false};
  auto move = std::async(std::launch::async, [&] {
    started = true;
    return tt.MoveTo({200, 10});
  });
  REQUIRE(WaitFor([&] {
    auto s = started.load() ? tt.ReadStatus() : Result<TurntableStatus>(MakeError(Error::Code::kInternal, ""));
    return s.ok() && s->moving;
  }));
  RequireOk(tt.Stop());
  auto r = move.get();
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == Error::Code::kCancelled);
}

TEST_CASE("sim RTU: enable, moves incl. 0/360, angles, status over the pty", "[sim][rtu]") {
  SimProcess sim(kRtuSim);
  REQUIRE_FALSE(sim.rtu_device.empty());
  ModbusTurntable tt(RtuOptions(sim));
  CHECK_THAT(tt.Describe(), Catch::StartsWith("modbus-rtu " + sim.rtu_device + " 115200 8N1 slave 1"));
  BasicMoves(tt);
}

TEST_CASE("sim RTU: corrupted CRC and exception replies are values, the driver recovers", "[sim][rtu][faults]") {
  SimProcess sim(kRtuSim);
  ModbusTurntable tt(RtuOptions(sim));
  RequireOk(tt.Connect());
  // Two corrupted replies (the simulator may count the reply to this very write
  // as the first): each is a kIo error naming the CRC, then the line works again.
  std::vector<Error> crc_errors;
  auto w = tt.WriteRegister(kKnobCorruptCrc, 2);
  if (!w.ok()) crc_errors.push_back(w.error());
  REQUIRE(WaitFor([&] {
    auto r = tt.ReadAngles();
    if (!r.ok()) crc_errors.push_back(r.error());
    return r.ok();
  }));
  REQUIRE(crc_errors.size() == 2);
  for (const auto& e : crc_errors) {
    CHECK(e.code == Error::Code::kIo);
    CHECK_THAT(e.message, Catch::Contains("bad CRC") && Catch::Contains(sim.rtu_device));
  }
  RequireOk(tt.ReadAngles());
  RequireOk(tt.WriteRegister(kKnobException, 1));
  auto e = tt.ReadStatus();
  REQUIRE_FALSE(e.ok());
  CHECK(e.error().code == Error::Code::kBusy);  // 0x04: the device asks to be asked again
  CHECK_THAT(e.error().message, Catch::Contains("exception reply"));
  RequireOk(tt.ReadStatus());
  RequireOk(tt.WriteRegister(kKnobDrop, 1));
  auto d = tt.ReadStatus();
  REQUIRE_FALSE(d.ok());
  CHECK(d.error().code == Error::Code::kTimeout);
  RequireOk(tt.ReadStatus());
  RequireOk(tt.Enable());
  MoveAndCheck(tt, {123, 321}, tt.options());
  CHECK(tt.Stats().errors == 4);
}

TEST_CASE("sim block: samples arrive at the configured rate, none lost uncounted", "[sim][block]") {
  SimProcess sim("time_scale: 5\nmodbus: {transport: tcp, port: 0}\nblock: {sample_rate_hz: 100}\n");
  ModbusTurntable tt(TcpOptions(sim));
  RequireOk(tt.Connect());
  BlockOptions bo;
  bo.serial.device = sim.block_device;
  bo.transport = TransportKind::kAuto;  // a path: termios
  SerialBlock block(bo);
  CHECK_THAT(block.Describe(), Catch::Contains(sim.block_device) && Catch::Contains("termios"));
  RequireOk(block.Open());
  std::vector<BlockSample> out;
  // Let the stream start, then measure the counter against simulation time.
  REQUIRE(WaitFor([&] { return block.Poll(out, 20ms).ok() && out.size() >= 10; }));
  out.clear();
  const double t0 = SimTimeS(tt);
  const auto start = Clock::now();
  while (Clock::now() - start < 2s) RequireOk(block.Poll(out, 20ms));
  const double t1 = SimTimeS(tt);
  RequireOk(block.Poll(out, 0ms));
  REQUIRE(out.size() > 100);
  const double span = static_cast<double>(out.back().counter - out.front().counter + 1);
  const double rate = span / (t1 - t0);
  INFO("samples " << out.size() << " counter span " << span << " sim time " << (t1 - t0) << " s");
  CHECK(rate == Approx(100.0).epsilon(0.05));
  const auto st = block.Stats();
  CHECK(st.frames_bad_crc == 0);
  CHECK(st.garbage_bytes == 0);
  // Every counter value in the span was either received or counted missing.
  CHECK(static_cast<double>(out.size() + st.samples_missing) >= span);
  // Physical values: 1e-6 m/s2 per count, gravity is about 9.8 m/s2 in total.
  const auto& s = out.back();
  const double g = std::sqrt(s.reading[0] * s.reading[0] + s.reading[1] * s.reading[1] + s.reading[2] * s.reading[2]);
  CHECK(g == Approx(9.81).epsilon(0.05));
  CHECK(s.temperature_c > 0);
  CHECK(s.temperature_c < 100);
}

TEST_CASE("sim block: injected garbage and dropped frames are counted exactly", "[sim][block][faults]") {
  SimProcess sim("time_scale: 5\nmodbus: {transport: tcp, port: 0}\n");
  ModbusTurntable tt(TcpOptions(sim));
  RequireOk(tt.Connect());
  BlockOptions bo;
  bo.serial.device = sim.block_device;
  SerialBlock block(bo);
  RequireOk(block.Open());
  std::vector<BlockSample> out;
  REQUIRE(WaitFor([&] { return block.Poll(out, 20ms).ok() && out.size() >= 10; }));
  SECTION("dropped frames") {
    const auto before = block.Stats();
    RequireOk(tt.WriteRegister(kKnobDropFrames, 25));
    REQUIRE(WaitFor([&] {
      auto k = tt.ReadRegisters(kKnobDropFrames, 1);
      return k.ok() && (*k)[0] == 0;
    }));
    const uint32_t mark = out.back().counter;
    REQUIRE(WaitFor([&] { return block.Poll(out, 20ms).ok() && out.back().counter > mark + 50; }));
    const auto after = block.Stats();
    CHECK(after.samples_missing - before.samples_missing == 25);
    CHECK(after.frames_bad_crc == 0);
    CHECK(after.garbage_bytes == 0);
  }
  SECTION("garbage bytes") {
    RequireOk(tt.WriteRegister(kKnobGarbage, 500));  // bytes per second
    const size_t n0 = out.size();
    REQUIRE(WaitFor([&] { return block.Poll(out, 20ms).ok() && block.Stats().garbage_bytes > 200; }, 10s));
    RequireOk(tt.WriteRegister(kKnobGarbage, 0));
    const size_t n1 = out.size();
    REQUIRE(WaitFor([&] { return block.Poll(out, 20ms).ok() && out.size() > n1 + 50; }));
    CHECK(out.size() > n0);
    // Nothing lost uncounted: the counter span is covered by received + missing.
    const auto st = block.Stats();
    const double span = static_cast<double>(out.back().counter - out.front().counter + 1);
    CHECK(static_cast<double>(out.size() + st.samples_missing) == span);
    CHECK(st.garbage_bytes > 200);
  }
}

TEST_CASE("sim gone: ports vanish as error values, no throw", "[sim][block][tcp]") {
  auto sim = std::make_unique<SimProcess>(kTcpSim);
  ModbusTurntable tt(TcpOptions(*sim));
  auto opts = TcpOptions(*sim);
  opts.reconnect = {10, 20, 2};
  ModbusTurntable fast_fail(opts);
  RequireOk(tt.Connect());
  RequireOk(fast_fail.Connect());
  BlockOptions bo;
  bo.serial.device = sim->block_device;
  SerialBlock block(bo);
  RequireOk(block.Open());
  std::vector<BlockSample> out;
  REQUIRE(WaitFor([&] { return block.Poll(out, 20ms).ok() && !out.empty(); }));
  sim->Kill();
  Status s = OkStatus();
  REQUIRE(WaitFor([&] { return !(s = block.Poll(out, 20ms)).ok(); }));
  CHECK(s.error().code == Error::Code::kIo);
  CHECK_FALSE(block.Open().ok());
  auto r = fast_fail.ReadAngles();
  REQUIRE_FALSE(r.ok());
  r = fast_fail.ReadAngles();  // now reconnecting: refused, bounded attempts
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == Error::Code::kNotConnected);
  CHECK_THAT(r.error().message, Catch::Contains("gave up after 2 attempts"));
}
