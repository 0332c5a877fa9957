// The simulated stand: axis dynamics stepped directly in sim time, and the
// controller behind the Modbus register map, served by an in-process
// Simulator to a real libmodbus client over TCP loopback and RTU over ptys.
#include <modbus/modbus.h>

#include <catch2/catch.hpp>
#include <cmath>

#include "sim_test_util.hpp"
#include "standcal/sim/registers.hpp"
#include "standcal/sim/simulator.hpp"
#include "standcal/sim/stand.hpp"

using namespace standcal;
using namespace std::chrono_literals;
using sim::Stand;
namespace cmd = sim::commands;
namespace bits = sim::status_bits;

namespace {
sim::StandOptions QuietStand() {
  sim::StandOptions o;
  o.speed_deg_s = {20, 30};
  o.accel_deg_s2 = {40, 60};
  o.overshoot = 0.1;
  o.settle_time_s = 0.5;
  o.encoder_noise_deg = 0;
  o.encoder_resolution_deg = 1e-4;
  o.controller_window_deg = 1e-3;
  o.in_position_time_s = 0.05;
  return o;
}
int32_t Counts(double deg) { return static_cast<int32_t>(std::llround(deg * 1e4)); }
}  // namespace

TEST_CASE("axis motion: trapezoidal profile, speed limit, overshoot and settling", "[sim][stand]") {
  Stand s(QuietStand(), 1);
  REQUIRE(s.Command(cmd::kEnable).empty());
  s.SetTargetCounts(0, Counts(90));
  s.SetTargetCounts(1, Counts(45));
  REQUIRE(s.Command(cmd::kMove).empty());
  CHECK((s.StatusWord() & bits::kMoving) != 0);
  CHECK((s.StatusWord() & bits::kInPosition) == 0);

  const double dt = 1e-3;
  double t = 0, max_vel_a = 0, max_vel_b = 0, max_ref_a = 0, max_ref_b = 0, peak_a = 0, beta_profile_end = -1,
         vel_mid = 0;
  bool passed_then_back = false;
  while (s.Moving() && t < 30) {
    s.Step(dt);
    t += dt;
    max_vel_a = std::max(max_vel_a, std::abs(s.axis(0).velocity()));
    max_vel_b = std::max(max_vel_b, std::abs(s.axis(1).velocity()));
    max_ref_a = std::max(max_ref_a, std::abs(s.axis(0).reference_velocity()));
    max_ref_b = std::max(max_ref_b, std::abs(s.axis(1).reference_velocity()));
    peak_a = std::max(peak_a, s.axis(0).position());
    if (beta_profile_end < 0 && !s.axis(1).profiling()) beta_profile_end = t;
    if (std::abs(t - 2.75) < dt / 2) vel_mid = s.axis(0).velocity();
    if (peak_a > 90 + 1e-3 && s.axis(0).position() < 90) passed_then_back = true;
  }
  // Trapezoid: t = d / v + v / a. α: 90/20 + 20/40 = 5.0 s; β: 45/30 + 30/60 = 2.0 s.
  CHECK(beta_profile_end == Approx(2.0).margin(0.01));
  CHECK(s.axis(0).profiling() == false);
  CHECK(t > 5.0);                              // cannot be faster than the speed limit allows
  CHECK(t < 5.0 + 1.2);                        // profile + settling + in-position time
  CHECK(vel_mid == Approx(20).epsilon(0.01));  // cruising at the speed limit
  // The profile never exceeds the speed limit; the servoed axis only by its
  // velocity overshoot when the acceleration phase ends (≈ a / ω_n).
  CHECK(max_ref_a <= 20 + 1e-9);
  CHECK(max_ref_b <= 30 + 1e-9);
  CHECK(max_ref_a > 20 - 1e-9);
  const double wa = s.axis(0).params().omega_n;
  CHECK(max_vel_a < 20 + 40 / wa);
  CHECK(max_vel_b < 30 + 60 / wa);
  // Overshoot past the target (deceleration ends with the axis ahead), then back.
  CHECK(peak_a > 90 + 0.05);
  CHECK(peak_a < 90 + 0.5);
  CHECK(passed_then_back);
  // Settled inside the controller window, in position.
  CHECK(std::abs(s.axis(0).position() - 90) <= 1e-3);
  CHECK(std::abs(s.axis(1).position() - 45) <= 1e-3);
  for (int i = 0; i < 100; ++i) s.Step(dt);
  CHECK((s.StatusWord() & bits::kInPosition) != 0);
  CHECK((s.StatusWord() & bits::kMoving) == 0);
  CHECK(s.ReadEncoderCounts(0) == Approx(900000).margin(10));
}

TEST_CASE("axis motion: short moves are triangular", "[sim][stand]") {
  Stand s(QuietStand(), 1);
  REQUIRE(s.Command(cmd::kEnable).empty());
  s.SetTargetCounts(0, Counts(1));
  REQUIRE(s.Command(cmd::kMove).empty());
  double t = 0, vmax = 0;
  while (s.axis(0).profiling()) {
    s.Step(1e-3);
    t += 1e-3;
    vmax = std::max(vmax, std::abs(s.axis(0).velocity()));
  }
  CHECK(t == Approx(2 * std::sqrt(1.0 / 40)).margin(0.01));  // 2 sqrt(d / a)
  CHECK(vmax < std::sqrt(40.0) * 1.1);
}

TEST_CASE("stand: encoder quantisation and noise", "[sim][stand]") {
  auto o = QuietStand();
  o.encoder_resolution_deg = 1e-3;
  o.initial_deg = {12.34567, 0};
  Stand s(o, 3);
  for (int i = 0; i < 20; ++i) CHECK(s.ReadEncoderCounts(0) % 10 == 0);
  o.encoder_resolution_deg = 0;
  o.encoder_noise_deg = 1e-3;
  Stand n(o, 3);
  double sum = 0, sum2 = 0;
  for (int i = 0; i < 2000; ++i) {
    const double c = n.ReadEncoderCounts(0) - 123456.7;
    sum += c;
    sum2 += c * c;
  }
  const double mean = sum / 2000, sd = std::sqrt(sum2 / 2000 - mean * mean);
  CHECK(std::abs(mean) < 1.5);
  CHECK(sd == Approx(10).epsilon(0.1));  // 1e-3° = 10 counts
}

TEST_CASE("stand: commands, faults and knobs", "[sim][stand]") {
  Stand s(QuietStand(), 1);
  auto run = [&](double seconds) {
    for (int i = 0; i < static_cast<int>(seconds / 1e-3); ++i) s.Step(1e-3);
  };
  SECTION("moves need enable") {
    CHECK_FALSE(s.Command(cmd::kMove).empty());
    CHECK(s.Command(cmd::kEnable).empty());
    CHECK((s.StatusWord() & bits::kEnabled) != 0);
    CHECK_FALSE(s.Command(99).empty());
  }
  SECTION("stall stops short but reports in position") {
    s.Command(cmd::kEnable);
    s.SetStall(1, 500);
    s.SetTargetCounts(1, Counts(10));
    REQUIRE(s.Command(cmd::kMove).empty());
    run(3);
    CHECK_FALSE(s.Moving());
    CHECK((s.StatusWord() & bits::kInPosition) != 0);
    CHECK(s.axis(1).position() == Approx(9.5).margin(1e-3));
    // Re-commanding does not help (the driver's retries then report a miss).
    REQUIRE(s.Command(cmd::kMove).empty());
    run(1);
    CHECK(s.axis(1).position() == Approx(9.5).margin(1e-3));
  }
  SECTION("e-stop stops the axes and blocks moves until reset") {
    s.Command(cmd::kEnable);
    s.SetTargetCounts(0, Counts(90));
    s.Command(cmd::kMove);
    run(1);
    s.TripEstop();
    CHECK((s.StatusWord() & bits::kEstop) != 0);
    CHECK(s.FaultCode() == sim::fault_codes::kEstop);
    run(1);
    const double stopped_at = s.axis(0).position();
    CHECK(stopped_at < 30);
    CHECK(std::abs(s.axis(0).velocity()) < 0.05);  // braked from 20 °/s
    CHECK_FALSE(s.Command(cmd::kMove).empty());
    CHECK_FALSE(s.Command(cmd::kEnable).empty());
    CHECK(s.Command(cmd::kEstopReset).empty());
    CHECK((s.StatusWord() & bits::kEstop) == 0);
    CHECK(s.FaultCode() == 0);
    CHECK(s.Command(cmd::kEnable).empty());
    CHECK(s.Command(cmd::kMove).empty());
    run(8);
    CHECK(s.axis(0).position() == Approx(90).margin(1e-3));
  }
  SECTION("targets outside [0, 360] degrees trip the limit fault") {
    s.Command(cmd::kEnable);
    s.SetTargetCounts(0, 3600001);
    CHECK_FALSE(s.Command(cmd::kMove).empty());
    CHECK((s.StatusWord() & (bits::kFault | bits::kLimit)) == (bits::kFault | bits::kLimit));
    CHECK(s.FaultCode() == sim::fault_codes::kLimit);
    CHECK(s.Command(cmd::kFaultReset).empty());
    CHECK(s.FaultCode() == 0);
    CHECK((s.StatusWord() & bits::kFault) == 0);
  }
  SECTION("home moves to zero and sets homed") {
    s.Command(cmd::kEnable);
    s.SetTargetCounts(0, Counts(5));
    s.Command(cmd::kMove);
    run(2);
    CHECK((s.StatusWord() & bits::kHomed) == 0);
    CHECK(s.Command(cmd::kHome).empty());
    run(2);
    CHECK((s.StatusWord() & bits::kHomed) != 0);
    CHECK(s.axis(0).position() == Approx(0).margin(1e-3));
  }
  SECTION("creep after settling drifts the angles") {
    s.Command(cmd::kEnable);
    run(0.2);
    const double before = s.axis(0).position();
    s.SetCreep(100);  // m°/s
    run(1);
    CHECK(s.axis(0).position() - before == Approx(0.1).margin(2e-3));
    CHECK((s.StatusWord() & bits::kInPosition) == 0);
  }
}

// ---------------------------------------------------------------- over Modbus

namespace {
sim::SimOptions FastSim(double time_scale = 20) {
  sim::SimOptions o;
  o.time_scale = time_scale;
  o.seed = 9;
  return o;
}
}  // namespace

TEST_CASE("modbus tcp: a move commanded over the wire, timed in sim time", "[sim][modbus]") {
  sim::Simulator s(FastSim());
  REQUIRE(s.Start().ok());
  REQUIRE(s.endpoints().tcp_port > 0);
  auto c = simtest::ModbusClient::Tcp(s.endpoints().tcp_port);
  REQUIRE(c.Connect());

  // Speed/accel registers report the configuration.
  CHECK(c.Read1(sim::reg::kAlphaSpeed) == 2000);
  CHECK(c.Read1(sim::reg::kBetaAccel) == 6000);

  // A move while disabled is rejected with an exception.
  REQUIRE(c.WriteTargets(Counts(30), Counts(20)));
  CHECK_FALSE(c.Write1(sim::reg::kCommand, cmd::kMove));
  CHECK(errno == EMBXILVAL);
  CHECK(c.ReadInt32(sim::reg::kAlphaTarget) == Counts(30));
  CHECK(c.ReadInt32(sim::reg::kBetaTarget) == Counts(20));

  REQUIRE(c.Write1(sim::reg::kCommand, cmd::kEnable));
  const uint32_t t0 = c.SimTimeMs();
  REQUIRE(c.Write1(sim::reg::kCommand, cmd::kMove));
  bool saw_moving = false;
  uint32_t t1 = 0;
  REQUIRE(simtest::WaitUntil(
      [&] {
        const uint16_t st = c.Read1(sim::reg::kStatus);
        if (st & bits::kMoving) saw_moving = true;
        if (saw_moving && (st & bits::kInPosition) && !(st & bits::kMoving)) {
          t1 = c.SimTimeMs();
          return true;
        }
        return false;
      },
      20s));
  CHECK(saw_moving);
  // α: 30/20 + 20/40 = 2.0 s of profile, then settling.
  const double took = (t1 - t0) / 1000.0;
  CHECK(took > 2.0);
  CHECK(took < 3.5);
  std::vector<uint16_t> act;
  REQUIRE(c.Read(sim::reg::kAlphaActual, 4, act));
  const auto a = static_cast<int32_t>(static_cast<uint32_t>(act[0]) << 16 | act[1]);
  const auto b = static_cast<int32_t>(static_cast<uint32_t>(act[2]) << 16 | act[3]);
  CHECK(std::abs(a - Counts(30)) <= 12);  // window 1e-3° = 10 counts, plus encoder noise
  CHECK(std::abs(b - Counts(20)) <= 12);

  // Registers outside the map and writes to read-only registers are refused.
  std::vector<uint16_t> v;
  CHECK_FALSE(c.Read(20, 2, v));
  CHECK(errno == EMBXILADD);
  CHECK_FALSE(c.Write1(sim::reg::kStatus, 1));
  CHECK(errno == EMBXILADD);
  CHECK_FALSE(c.Write1(sim::reg::kSimTimeMs, 1));
  // The sim clock runs time_scale times faster than the wall clock.
  const auto w0 = simtest::Clock::now();
  const uint32_t s0 = c.SimTimeMs();
  simtest::WaitUntil([&] { return c.SimTimeMs() - s0 >= 4000; }, 10s);
  const double wall = std::chrono::duration<double>(simtest::Clock::now() - w0).count();
  const double ratio = (c.SimTimeMs() - s0) / 1000.0 / wall;
  CHECK(ratio > 20 * 0.6);
  CHECK(ratio < 20 * 1.4);
}

TEST_CASE("modbus tcp: fault knobs over the wire", "[sim][modbus][faults]") {
  sim::Simulator s(FastSim());
  REQUIRE(s.Start().ok());
  auto c = simtest::ModbusClient::Tcp(s.endpoints().tcp_port);
  c.SetTimeout(0.3);
  REQUIRE(c.Connect());

  SECTION("101 drops the next N requests, 102 answers with exception 0x04") {
    REQUIRE(c.Write1(sim::reg::kDropRequests, 2));
    std::vector<uint16_t> v;
    CHECK_FALSE(c.Read(sim::reg::kStatus, 1, v));
    CHECK(errno == ETIMEDOUT);
    CHECK_FALSE(c.Read(sim::reg::kStatus, 1, v));
    CHECK(c.Read(sim::reg::kStatus, 1, v));
    CHECK(s.Snapshot().server.dropped == 2);
    REQUIRE(c.Write1(sim::reg::kExceptionReplies, 1));
    CHECK_FALSE(c.Read(sim::reg::kStatus, 1, v));
    CHECK(errno == EMBXSFAIL);
    CHECK(c.Read(sim::reg::kStatus, 1, v));
  }
  SECTION("100 delays every reply") {
    REQUIRE(c.Write1(sim::reg::kResponseDelayMs, 150));
    const auto t0 = simtest::Clock::now();
    CHECK(c.Read1(sim::reg::kResponseDelayMs) == 150);
    CHECK(simtest::Clock::now() - t0 >= 150ms);
    REQUIRE(c.Write1(sim::reg::kResponseDelayMs, 0));
    const auto t1 = simtest::Clock::now();
    c.Read1(sim::reg::kStatus);
    CHECK(simtest::Clock::now() - t1 < 100ms);
  }
  SECTION("104 closes the connection and refuses reconnects for N ms") {
    // A window long enough that a loaded machine (the sanitized stage) still
    // tries the refused reconnect inside it.
    REQUIRE(c.Write1(sim::reg::kDisconnectMs, 3000));
    const auto t0 = simtest::Clock::now();
    // The old connection is closed by the server (a reset or end of stream;
    // a mere timeout on a loaded machine says nothing about the close).
    CHECK(simtest::WaitUntil(
        [&] {
          std::vector<uint16_t> v;
          return !c.Read(sim::reg::kStatus, 1, v) && errno != ETIMEDOUT;
        },
        2s));
    c.Close();
    CHECK_FALSE(c.Connect());  // refused inside the window
    CHECK(errno == ECONNREFUSED);
    CHECK(simtest::WaitUntil([&] { return c.Connect(); }, 8s, 20ms));
    CHECK(simtest::Clock::now() - t0 >= 2500ms);
    CHECK(c.Read1(sim::reg::kStatus) == c.Read1(sim::reg::kStatus));
    CHECK(s.Snapshot().server.forced_disconnects == 1);
  }
  SECTION("107 trips the e-stop, 5 resets it; 108 drive fault, 7 resets it") {
    REQUIRE(c.Write1(sim::reg::kEstop, 1));
    CHECK((c.Read1(sim::reg::kStatus) & bits::kEstop) != 0);
    CHECK(c.Read1(sim::reg::kFaultCode) == sim::fault_codes::kEstop);
    CHECK_FALSE(c.Write1(sim::reg::kCommand, cmd::kEnable));
    REQUIRE(c.Write1(sim::reg::kCommand, cmd::kEstopReset));
    CHECK((c.Read1(sim::reg::kStatus) & bits::kEstop) == 0);
    REQUIRE(c.Write1(sim::reg::kDriveFault, 1));
    CHECK((c.Read1(sim::reg::kStatus) & bits::kFault) != 0);
    CHECK(c.Read1(sim::reg::kFaultCode) == sim::fault_codes::kDrive);
    REQUIRE(c.Write1(sim::reg::kCommand, cmd::kFaultReset));
    CHECK(c.Read1(sim::reg::kFaultCode) == 0);
    CHECK(c.Write1(sim::reg::kCommand, cmd::kEnable));
  }
  SECTION("105/106 stall: the axis stops short and the encoder shows it") {
    REQUIRE(c.Write(sim::reg::kStallMdeg, {250, 0}));  // 0.25° short on alpha
    REQUIRE(c.Write1(sim::reg::kCommand, cmd::kEnable));
    REQUIRE(c.WriteTargets(Counts(10), 0));
    REQUIRE(c.Write1(sim::reg::kCommand, cmd::kMove));
    REQUIRE(simtest::WaitUntil(
        [&] {
          const auto st = c.Read1(sim::reg::kStatus);
          return (st & bits::kInPosition) && !(st & bits::kMoving);
        },
        20s));
    CHECK(c.ReadInt32(sim::reg::kAlphaActual) == Approx(Counts(9.75)).margin(12));
  }
}

TEST_CASE("modbus rtu over a pty pair: reads, writes and corrupted CRCs", "[sim][modbus][rtu]") {
  auto o = FastSim();
  o.modbus.transport = sim::Transport::kRtu;
  o.modbus.unit_id = 7;
  sim::Simulator s(o);
  REQUIRE(s.Start().ok());
  const auto lines = s.endpoints().Lines();
  REQUIRE(lines[0].rfind("modbus-rtu /dev/pts/", 0) == 0);
  auto c = simtest::ModbusClient::Rtu(s.endpoints().rtu_path, 7);
  c.SetTimeout(0.5);
  REQUIRE(c.Connect());
  REQUIRE(c.WriteTargets(Counts(123.4567), Counts(359.9)));
  CHECK(c.ReadInt32(sim::reg::kAlphaTarget) == Counts(123.4567));
  CHECK(c.ReadInt32(sim::reg::kBetaTarget) == Counts(359.9));
  CHECK(c.Read1(sim::reg::kBetaSpeed) == 3000);
  REQUIRE(c.Write1(sim::reg::kCorruptCrc, 2));
  std::vector<uint16_t> v;
  CHECK_FALSE(c.Read(sim::reg::kStatus, 1, v));
  CHECK(errno == EMBBADCRC);
  modbus_flush(c.ctx());
  CHECK_FALSE(c.Read(sim::reg::kStatus, 1, v));
  CHECK(errno == EMBBADCRC);
  modbus_flush(c.ctx());
  CHECK(c.Read(sim::reg::kCorruptCrc, 1, v));
  CHECK(v[0] == 0);
  CHECK(s.Snapshot().server.crc_corrupted == 2);
  // Another slave id gets no answer.
  auto other = simtest::ModbusClient::Rtu(s.endpoints().rtu_path, 8);
  other.SetTimeout(0.2);
  c.Close();
  REQUIRE(other.Connect());
  CHECK_FALSE(other.Read(sim::reg::kStatus, 1, v));
  CHECK(errno == ETIMEDOUT);
}
