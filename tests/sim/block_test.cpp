// The simulated block: its reading model, the frame stream (parsed with the
// drivers' FrameParser), and the stream served on a pty by a running
// Simulator, with its rate measured against the sim-time register.
#include <catch2/catch.hpp>
#include <cmath>
#include <numeric>
#include <thread>

#include "sim_test_util.hpp"
#include "standcal/drivers/block_frame.hpp"
#include "standcal/sim/block.hpp"
#include "standcal/sim/registers.hpp"
#include "standcal/sim/simulator.hpp"

using namespace standcal;
using namespace std::chrono_literals;

namespace {
sim::BlockOptions QuietBlock() {
  sim::BlockOptions b;
  b.warmup.amplitude.setZero();
  b.warmup.after_move.setZero();
  b.drift.setZero();
  return b;
}
std::vector<drivers::RawFrame> Parse(const std::vector<uint8_t>& bytes, drivers::FrameParser& p) {
  std::vector<drivers::RawFrame> out;
  p.Feed(bytes.data(), bytes.size(), out);
  return out;
}
}  // namespace

TEST_CASE("block model: warm-up, drift, knobs, temperature", "[sim][block]") {
  sim::BlockOptions b;
  b.warmup.amplitude = Eigen::Vector3d(1e-2, 0, 0);
  b.warmup.after_move = Eigen::Vector3d(0, 2e-2, 0);
  b.warmup.tau_s = 10;
  b.drift = Eigen::Vector3d(0, 0, 1e-4);
  sim::TrueErrors e;
  sim::BlockModel m(b, e, 1);
  CHECK(m.Offset(0)(0) == Approx(1e-2));
  CHECK(m.Offset(10)(0) == Approx(1e-2 / M_E));
  CHECK(m.Offset(50)(2) == Approx(50 * 1e-4));
  CHECK(m.Offset(50)(1) == 0);
  m.MoveEnded(50);
  CHECK(m.Offset(50)(1) == Approx(2e-2));
  CHECK(m.Offset(60)(1) == Approx(2e-2 / M_E));
  m.SetExtraDrift(1000, 100);  // µg/s
  CHECK(m.Offset(110)(0) - m.Offset(100)(0) ==
        Approx(10 * 1000e-6 * e.g_model + (std::exp(-11.0) - std::exp(-10.0)) * 1e-2).epsilon(1e-6));
  m.SetExtraDrift(0, 120);
  CHECK(m.Offset(130)(0) == Approx(1e-2 * std::exp(-13.0)).margin(1e-12));
  CHECK(m.TemperatureC(0) == Approx(b.temperature.initial_c));
  CHECK(m.TemperatureC(1e6) == Approx(b.temperature.initial_c + b.temperature.rise_c));
  // Noise: the sample spread matches block.noise.
  sim::BlockOptions q = QuietBlock();
  q.noise = Eigen::Vector3d(1e-3, 2e-3, 0);
  sim::BlockModel n(q, e, 2);
  double s1 = 0, s11 = 0, s2 = 0, s22 = 0;
  for (int i = 0; i < 4000; ++i) {
    const Eigen::Vector3d f = n.Reading(1.0, 0.3, 0.2) - sim::ExactReading(e, 0.3, 0.2);
    s1 += f(0), s11 += f(0) * f(0), s2 += f(1), s22 += f(1) * f(1);
    CHECK(f(2) == Approx(0).margin(1e-12));
  }
  CHECK(std::sqrt(s11 / 4000) == Approx(1e-3).epsilon(0.05));
  CHECK(std::sqrt(s22 / 4000) == Approx(2e-3).epsilon(0.05));
  // Vibration adds a sinusoid of the given amplitude (µg of ĝ).
  n.SetVibration(1000);
  double vmax = 0;
  for (int i = 0; i < 1000; ++i) vmax = std::max(vmax, std::abs(n.Offset(i * 1e-3)(2)));
  CHECK(vmax == Approx(1000e-6 * e.g_model).epsilon(0.02));
}

TEST_CASE("block stream: frames, counter, drop and freeze, garbage", "[sim][block]") {
  sim::TrueErrors e;
  e.g = 9.81;
  sim::BlockOptions b = QuietBlock();
  b.noise.setZero();
  sim::BlockStream s(b, e, 1);
  drivers::FrameParser p;
  std::vector<uint8_t> bytes;
  s.Advance(1.0, 0.0, 0.0, bytes);
  CHECK(bytes.size() == 100 * drivers::kFrameSize);
  auto frames = Parse(bytes, p);
  REQUIRE(frames.size() == 100);
  for (size_t i = 0; i < frames.size(); ++i) CHECK(frames[i].counter == i);
  // At α = β = 0, no errors: (0, 0, g) in counts of 1e-6 m/s².
  CHECK(frames[0].counts[0] == 0);
  CHECK(frames[0].counts[2] == 9810000);
  CHECK(frames[0].temperature_centi_c == std::lround(b.temperature.initial_c * 100));

  s.DropFrames(3);
  bytes.clear();
  s.Advance(1.5, 0, 0, bytes);
  frames = Parse(bytes, p);
  CHECK(frames.size() == 47);
  CHECK(p.stats().samples_missing == 3);
  CHECK(s.stats().frames_dropped == 3);

  s.Freeze(200, 1.5);  // ms
  bytes.clear();
  s.Advance(2.0, 0, 0, bytes);
  frames = Parse(bytes, p);
  CHECK(frames.size() == 31);             // 50 instants, 19 inside [1.5 s, 1.7 s)
  CHECK(p.stats().samples_missing == 3);  // a freeze is silence, not a gap
  CHECK(frames.front().counter == 150);

  s.SetGarbageRate(1000);
  bytes.clear();
  s.Advance(3.0, 0, 0, bytes);
  frames = Parse(bytes, p);
  CHECK(frames.size() == 100);
  CHECK(s.stats().garbage_bytes == 1000);
  CHECK(p.stats().garbage_bytes >= 1000);
  CHECK(p.stats().samples_missing == 3);
}

TEST_CASE("block stream: 4 kHz blocks, and a bit error rate on the line (knob 124)", "[sim][block]") {
  sim::TrueErrors e;
  e.g = 9.81;
  sim::BlockOptions b = QuietBlock();
  b.sample_rate_hz = 4000;  // a MEMS block's rate
  REQUIRE(b.Validate().ok());
  sim::BlockStream s(b, e, 3);
  drivers::FrameParser p;
  std::vector<uint8_t> bytes;
  s.Advance(1.0, 0.0, 0.0, bytes);
  auto frames = Parse(bytes, p);
  REQUIRE(frames.size() == 4000);
  CHECK(frames.back().counter == 3999);
  sim::BlockOptions too_fast = b;
  too_fast.sample_rate_hz = 4001;
  CHECK_THAT(too_fast.Validate().error().message, Catch::Contains("[1, 4000]"));

  // 1e-4 per bit, 176 bits a frame: about 1.7 % of frames hit, independently.
  s.SetBitErrorRate(1e-4);
  bytes.clear();
  s.Advance(26.0, 0, 0, bytes);  // 100,000 frames, 17.6 Mbit
  const uint64_t bits = 8 * bytes.size();
  const double expected = 1e-4 * double(bits);
  CHECK(std::abs(double(s.stats().bits_flipped) - expected) < 5 * std::sqrt(expected));
  frames = Parse(bytes, p);
  const uint64_t lost = 100000 - frames.size();
  // A frame with a flipped bit fails its CRC (or loses its sync): each error
  // costs its frame, rarely two errors share one.
  CHECK(double(lost) > 0.95 * double(s.stats().bits_flipped));
  CHECK(lost <= s.stats().bits_flipped);
  CHECK(p.stats().samples_missing == lost);
  s.SetBitErrorRate(0);
  bytes.clear();
  const uint64_t flipped = s.stats().bits_flipped;
  s.Advance(27.0, 0, 0, bytes);
  CHECK(s.stats().bits_flipped == flipped);
  CHECK(Parse(bytes, p).size() == 4000);
  // Knob 124 takes parts per 10^9 (1000 = 1e-6), over Modbus and in faults:.
  CHECK(sim::reg::Writable(sim::reg::kBitErrorPpb));
  CHECK_FALSE(sim::reg::Writable(sim::reg::kSimTimeMs));
  CHECK(sim::FaultKnobRegister("bit_error_ppb") == sim::reg::kBitErrorPpb);
}

// ---------------------------------------------------------------- over the pty

namespace {
struct Running {
  explicit Running(sim::SimOptions o) : sim(std::move(o)) {
    const Status started = sim.Start();
    if (!started.ok()) throw std::runtime_error(started.error().message);
  }
  sim::Simulator sim;
};
sim::SimOptions StreamSim() {
  sim::SimOptions o;
  o.time_scale = 10;
  o.seed = 4;
  o.block.warmup.amplitude.setZero();
  o.block.drift.setZero();
  return o;
}
// Mean of accelerometer p's counts over frames [from, to).
double Mean(const std::vector<drivers::RawFrame>& f, size_t from, size_t to, int p) {
  double s = 0;
  for (size_t i = from; i < to; ++i) s += f[i].counts[p];
  return s / static_cast<double>(to - from);
}
double Sd(const std::vector<drivers::RawFrame>& f, size_t from, size_t to, int p) {
  const double m = Mean(f, from, to, p);
  double s = 0;
  for (size_t i = from; i < to; ++i) s += (f[i].counts[p] - m) * (f[i].counts[p] - m);
  return std::sqrt(s / static_cast<double>(to - from));
}
}  // namespace

TEST_CASE("block stream over the pty: parses, no gaps, rate in sim time, readings", "[sim][block][pty]") {
  Running r(StreamSim());
  const auto& ep = r.sim.endpoints();
  REQUIRE(ep.block_path.rfind("/dev/pts/", 0) == 0);
  simtest::BlockReader reader(ep.block_path);
  auto c = simtest::ModbusClient::Tcp(ep.tcp_port);
  REQUIRE(c.Connect());
  auto& frames = reader.frames();
  REQUIRE(simtest::WaitUntil(
      [&] {
        reader.Pump();
        return frames.size() >= 2;
      },
      5s));
  const auto base = reader.stats();
  const size_t n0 = frames.size();
  const uint32_t counter0 = frames.back().counter;
  const uint32_t sim0 = c.SimTimeMs();
  const auto wall0 = simtest::Clock::now();
  REQUIRE(simtest::WaitUntil(
      [&] {
        reader.Pump();
        return c.SimTimeMs() - sim0 >= 4000;
      },
      10s));
  reader.Pump();
  const uint32_t sim1 = c.SimTimeMs();
  REQUIRE(simtest::WaitUntil(
      [&] {
        reader.Pump();
        return frames.back().counter * 10.0 >= sim1 - 20;
      },
      2s));
  const double wall = std::chrono::duration<double>(simtest::Clock::now() - wall0).count();
  const auto& st = reader.stats();
  INFO("bytes lost by the sim: " << r.sim.Snapshot().server.block_bytes_lost);
  CHECK(st.samples_missing == base.samples_missing);
  CHECK(st.frames_bad_crc == base.frames_bad_crc);
  CHECK(st.garbage_bytes == base.garbage_bytes);
  for (size_t i = n0; i < frames.size(); ++i) REQUIRE(frames[i].counter == frames[i - 1].counter + 1);
  // Counter against the sim clock: sample_rate (100 Hz) samples per sim second.
  const double rate = (frames.back().counter - counter0) / ((sim1 - sim0) / 1000.0);
  CHECK(rate == Approx(100).epsilon(0.05));
  // And time_scale (10) sim seconds per wall second: ~1000 frames per wall second.
  const double wall_rate = (frames.size() - n0) / wall;
  CHECK(wall_rate > 1000 * 0.6);
  CHECK(wall_rate < 1000 * 1.4);
  // Readings: the exact model at the start position (α̃ = β̃ = 0) plus noise.
  const Eigen::Vector3d expect = sim::ExactReading(r.sim.truth().errors, 0, 0) / 1e-6;
  for (int p = 0; p < 3; ++p) CHECK(Mean(frames, n0, frames.size(), p) == Approx(expect(p)).margin(300));
  CHECK(std::abs(expect(2) - 9.81e6) > 2e4);  // the errors are visible (the check above is not vacuous)
  CHECK(Sd(frames, n0, frames.size(), 0) == Approx(1e-3 / 1e-6).epsilon(0.2));
  CHECK(frames.back().temperature_centi_c >= 2399);
  CHECK(frames.back().temperature_centi_c <= 2402);
}

TEST_CASE(
    "block stream over the pty: a reader that stops reading loses bytes, as on a real port, one that reads "
    "does not",
    "[sim][block][pty]") {
  Running r(StreamSim());  // 1000 frames of 22 bytes per wall second: a pty's 18 KiB last under a second
  simtest::BlockReader reader(r.sim.endpoints().block_path);
  REQUIRE(simtest::WaitUntil(
      [&] {
        reader.Pump();
        return reader.frames().size() >= 200;
      },
      5s));
  CHECK(r.sim.Snapshot().server.block_bytes_lost == 0);
  // Not read for 2 s: the line discipline stays full, the simulator drops
  // what the pty cannot take (a stalled kernel worker alone would not).
  std::this_thread::sleep_for(2s);
  REQUIRE(simtest::WaitUntil(
      [&] {
        reader.Pump();
        return r.sim.Snapshot().server.block_bytes_lost > 10000;
      },
      5s));
  // The gap shows in the counter once the reader is past what the pty held.
  REQUIRE(simtest::WaitUntil(
      [&] {
        reader.Pump();
        return reader.stats().samples_missing > 500;
      },
      5s));
  const auto missing = reader.stats().samples_missing;
  // Reading again: no more is lost.
  const uint64_t lost = r.sim.Snapshot().server.block_bytes_lost;
  const auto until = simtest::Clock::now() + 1s;
  while (simtest::Clock::now() < until) reader.Pump();
  CHECK(r.sim.Snapshot().server.block_bytes_lost == lost);
  CHECK(reader.stats().samples_missing <= missing + 1);  // the gap, once; nothing new
}

TEST_CASE("block stream over the pty: injected faults show up in the parser", "[sim][block][pty][faults]") {
  Running r(StreamSim());
  const auto& ep = r.sim.endpoints();
  simtest::BlockReader reader(ep.block_path);
  auto c = simtest::ModbusClient::Tcp(ep.tcp_port);
  REQUIRE(c.Connect());
  auto& frames = reader.frames();
  REQUIRE(simtest::WaitUntil(
      [&] {
        reader.Pump();
        return frames.size() >= 2;
      },
      5s));
  const auto base = reader.stats();
  auto pump_for_sim_ms = [&](uint32_t ms) {
    const uint32_t t0 = c.SimTimeMs();
    return simtest::WaitUntil(
        [&] {
          reader.Pump();
          return c.SimTimeMs() - t0 >= ms;
        },
        10s);
  };

  SECTION("112 drops N frames: the counter shows the gap") {
    REQUIRE(c.Write1(sim::reg::kDropFrames, 7));
    REQUIRE(pump_for_sim_ms(500));
    reader.Pump();
    CHECK(reader.stats().samples_missing - base.samples_missing == 7);
    CHECK(c.Read1(sim::reg::kDropFrames) == 0);
    CHECK(reader.stats().frames_bad_crc == base.frames_bad_crc);
  }
  SECTION("111 injects garbage bytes: counted, frames still parse") {
    const size_t n0 = frames.size();
    REQUIRE(c.Write1(sim::reg::kGarbageBytesS, 300));
    REQUIRE(pump_for_sim_ms(2000));
    REQUIRE(c.Write1(sim::reg::kGarbageBytesS, 0));
    REQUIRE(pump_for_sim_ms(100));
    const uint64_t injected = r.sim.Snapshot().block.garbage_bytes;
    CHECK(injected >= 500);
    CHECK(reader.stats().garbage_bytes - base.garbage_bytes >= injected);
    CHECK(reader.stats().samples_missing == base.samples_missing);
    CHECK(frames.size() - n0 >= 200);
  }
  SECTION("113 freezes the stream: silence without a counter gap") {
    REQUIRE(c.Write1(sim::reg::kFreezeMs, 1000));
    CHECK(c.Read1(sim::reg::kFreezeMs) > 0);
    REQUIRE(simtest::WaitUntil(
        [&] {
          reader.Pump();
          return c.Read1(sim::reg::kFreezeMs) == 0;
        },
        10s));
    REQUIRE(pump_for_sim_ms(300));
    reader.Pump();
    const uint32_t now = c.SimTimeMs();
    REQUIRE(simtest::WaitUntil(
        [&] {
          reader.Pump();
          return frames.back().counter * 10.0 >= now - 1000 - 30;
        },
        2s));
    CHECK(reader.stats().samples_missing == base.samples_missing);
    // The counter is ~100 samples (1 s) behind the sim clock.
    const double deficit = now / 10.0 - (frames.back().counter + 1);
    CHECK(deficit == Approx(100).margin(8));
  }
  SECTION("109 vibration and 110 extra drift reach the readings") {
    REQUIRE(pump_for_sim_ms(1000));
    const size_t a = frames.size();
    REQUIRE(pump_for_sim_ms(1000));
    const size_t b = frames.size();
    const double quiet = Sd(frames, a, b, 0);
    REQUIRE(c.Write1(sim::reg::kVibrationUg, 20000));
    REQUIRE(pump_for_sim_ms(1000));
    const size_t d = frames.size();
    CHECK(Sd(frames, b + 5, d, 0) > 50 * quiet);
    REQUIRE(c.Write1(sim::reg::kVibrationUg, 0));
    REQUIRE(pump_for_sim_ms(200));
    const size_t e0 = frames.size();
    REQUIRE(pump_for_sim_ms(500));
    const double before = Mean(frames, e0, frames.size(), 1);
    REQUIRE(c.Write1(sim::reg::kExtraDriftUgS, 5000));
    REQUIRE(pump_for_sim_ms(3000));
    const size_t f0 = frames.size();
    REQUIRE(pump_for_sim_ms(500));
    const double after = Mean(frames, f0, frames.size(), 1);
    // ~3.25 s at 5000 µg/s ≈ 0.16 m/s² = 160000 counts (noise 1000 counts).
    CHECK(after - before > 120000);
    CHECK(after - before < 200000);
  }
}
