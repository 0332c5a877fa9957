// Every shipped device description (config/devices/) served by standsim and
// driven by the real drivers over a real TCP socket or pseudo-terminal:
// command-set stands (connect, enable, moves incl. 0/360, encoders, status;
// dropped replies, NAKs, garbled replies, disconnects, e-stop, stall, stop)
// and block formats (samples, garbage, dropped and corrupted frames). Faults
// are injected through the simulator's Modbus control port (knobs 100-139),
// which with a command set served acts on the command-set server.
#include <catch2/catch.hpp>

#ifndef STANDSIM_PATH

TEST_CASE("standsim device tests are built (a standsim target exists)", "[devices]") {
  // A missing prerequisite is a failure, never a pass.
  FAIL("standsim was not a CMake target when test_drivers was configured: the device integration tests cannot run");
}

#else

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <future>
#include <sstream>
#include <string>
#include <vector>

#include "drivers_test_util.hpp"
#include "standcal/config/section.hpp"
#include "standcal/drivers/command_turntable.hpp"
#include "standcal/drivers/factory.hpp"
#include "standcal/drivers/modbus_turntable.hpp"
#include "standcal/drivers/serial_block.hpp"

using namespace standcal;
using namespace standcal::drivers;
using namespace std::chrono_literals;
using drivertest::MoveAndCheck;
using drivertest::RequireOk;
using drivertest::SimProcess;
using drivertest::WaitFor;

namespace {

const std::string kDevices = STANDCAL_DEVICES_DIR;
constexpr uint16_t kKnobDelayMs = 100, kKnobDrop = 101, kKnobException = 102, kKnobCorrupt = 103,
                   kKnobDisconnectMs = 104, kKnobStallMdeg = 105, kKnobEstop = 107, kKnobGarbage = 111,
                   kKnobDropFrames = 112, kKnobCorruptFrames = 117, kKnobRefuseMoves = 122, kKnobFatal = 123;

struct Stand {
  const char* file;
  const char* transport;  // tcp | pty
};
const Stand kStands[] = {{"turntable-addressed-bam32.yaml", "tcp"},
                         {"turntable-addressed-bam32.yaml", "pty"},
                         {"turntable-scpi-decimal.yaml", "tcp"},
                         {"turntable-scpi-decimal.yaml", "pty"}};

std::string SimConfig(const Stand& s, const std::string& extra = "") {
  return std::string("time_scale: 20\nseed: 3\nmodbus: {transport: tcp, port: 0}\ncommand: {description: ") + kDevices +
         "/" + s.file + ", transport: " + s.transport + "}\n" + extra;
}

// The control port: Modbus to the simulator's knob registers.
ModbusTurntable Control(const SimProcess& sim) {
  TurntableOptions o;
  o.tcp.host = sim.tcp_host;
  o.tcp.port = sim.tcp_port;
  return ModbusTurntable(o);
}

TurntableOptions CommandOptionsFor(const SimProcess& sim, const Stand& s) {
  TurntableOptions o = TurntableOptions::FromYaml(
      config::Section::LoadString("turntable:\n  protocol: command\n  command:\n    description: " + kDevices + "/" +
                                      s.file + "\n    tcp: {port: 1}\n",
                                  "test.yaml")
          .Child("turntable"));
  if (std::string(s.transport) == "tcp") {
    REQUIRE(sim.command_port > 0);
    o.command.host = sim.command_host;
    o.command.port = sim.command_port;
  } else {
    REQUIRE_FALSE(sim.command_device.empty());
    o.command.transport = CommandOptions::Transport::kSerial;
    o.command.serial.device = sim.command_device;
    o.command.serial.baud = 115200;
    o.command.serial_transport = TransportKind::kTermios;
  }
  o.poll_interval_ms = 10;
  o.move_timeout_s = 20;
  o.reconnect = {50, 400, 8};
  return o;
}

}  // namespace

TEST_CASE("every shipped command set: enable, moves incl. 0/360, encoders and status over TCP and a pty",
          "[devices][command]") {
  for (const Stand& s : kStands) {
    INFO(s.file << " over " << s.transport);
    SimProcess sim(SimConfig(s));
    const TurntableOptions o = CommandOptionsFor(sim, s);
    auto tt = MakeTurntable(o);
    RequireOk(tt->Connect());
    auto st = tt->ReadStatus();
    RequireOk(st);
    CHECK_FALSE(st->enabled);
    CHECK_FALSE(st->fault);
    RequireOk(tt->Enable());
    for (AnglePair t :
         {AnglePair{10, 20}, AnglePair{359.5, 0.25}, AnglePair{360, 360}, AnglePair{0, 0}, AnglePair{45.1234, 270.5}})
      MoveAndCheck(*tt, t, o);
    const IoStats io = tt->Stats();
    CHECK(io.errors == 0);
    CHECK(io.reads_ok > 10);
    CHECK(io.writes_ok >= 6);  // enable + five moves
  }
}

// The styles from public manuals (config/devices/): a command per axis
// with the state in every reply (Zaber ASCII), silent commands with ERR?
// and replies of several lines and the unterminated #5 (PI GCS), the SCPI
// error queue with *OPC? and NR3 (scpi-nr3).
const Stand kManualStands[] = {{"turntable-zaber-ascii.yaml", "tcp"}, {"turntable-zaber-ascii.yaml", "pty"},
                               {"turntable-pi-gcs.yaml", "tcp"},      {"turntable-pi-gcs.yaml", "pty"},
                               {"turntable-scpi-nr3.yaml", "tcp"},    {"turntable-scpi-nr3.yaml", "pty"}};

TEST_CASE("the controller styles from public manuals: enable, moves incl. 0/360, encoders, status, over TCP and a pty",
          "[devices][command]") {
  for (const Stand& s : kManualStands) {
    INFO(s.file << " over " << s.transport);
    SimProcess sim(SimConfig(s));
    const TurntableOptions o = CommandOptionsFor(sim, s);
    auto tt = MakeTurntable(o);
    RequireOk(tt->Connect());
    auto st = tt->ReadStatus();
    RequireOk(st);
    CHECK_FALSE(st->fault);
    CHECK_FALSE(st->moving);
    RequireOk(tt->Enable());
    const bool enabled_flag = o.command.set.StatusHasFlag("enabled");
    for (AnglePair t :
         {AnglePair{10, 20}, AnglePair{359.5, 0.25}, AnglePair{360, 360}, AnglePair{0, 0}, AnglePair{45.1234, 270.5}})
      MoveAndCheck(*tt, t, o, enabled_flag);
    const IoStats io = tt->Stats();
    CHECK(io.errors == 0);
    CHECK(io.reads_ok > 10);
  }
}

TEST_CASE("the controller styles from public manuals: busy is asked again, refusals and garbled replies told apart",
          "[devices][command][faults]") {
  for (const Stand& s : {kManualStands[0], kManualStands[4]}) {
    INFO(s.file << " over " << s.transport);
    SimProcess sim(SimConfig(s));
    ModbusTurntable control = Control(sim);
    RequireOk(control.Connect());
    CommandTurntable tt(CommandOptionsFor(sim, s));
    RequireOk(tt.Connect());
    RequireOk(tt.Enable());
    const bool enabled_flag = tt.options().command.set.StatusHasFlag("enabled");
    // Busy (knob 102): Zaber's "RJ ... AGAIN", SCPI's queued code 100: transient, the move goes through.
    RequireOk(control.WriteRegister(kKnobException, 2));
    MoveAndCheck(tt, {30, 40}, tt.options(), enabled_flag);
    // A refused move (knob 122): kRefused with the controller's words, the axes did not move.
    RequireOk(control.WriteRegister(kKnobRefuseMoves, 1));
    auto r = tt.MoveTo({50, 60});
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == Error::Code::kRefused);
    CHECK_THAT(r.error().message, Catch::Contains("move refused (simulator knob refuse_moves)"));
    auto at = tt.ReadAngles();
    RequireOk(at);
    CHECK(std::abs(AngleErrorDeg(at->angles.alpha_deg, 30)) < 0.01);
    MoveAndCheck(tt, {50, 60}, tt.options(), enabled_flag);
    // One garbled reply is asked again; replies that stay garbled are a protocol error naming
    // the description and the bytes, after the description's retries only (no reconnect storm).
    RequireOk(control.WriteRegister(kKnobCorrupt, 1));
    RequireOk(tt.ReadAngles());
    const uint64_t reconnects = tt.Stats().reconnects;
    RequireOk(control.WriteRegister(kKnobCorrupt, 1000));
    auto g = tt.ReadAngles();
    REQUIRE_FALSE(g.ok());
    CHECK(g.error().code == Error::Code::kProtocol);
    CHECK_THAT(g.error().message, Catch::Contains("does not match the description") && Catch::Contains(s.file) &&
                                      Catch::Contains("<0xFF>") && Catch::Contains("(3 attempts)"));
    CHECK(tt.Stats().reconnects - reconnects <= 3);
    RequireOk(control.WriteRegister(kKnobCorrupt, 0));
    // A fatal error (knob 123): kFatal with its text where the description has the class
    // (scpi-nr3's -300), a refusal where it has none (zaber-ascii).
    RequireOk(control.WriteRegister(kKnobFatal, 1));
    auto f = tt.MoveTo({70, 80});
    REQUIRE_FALSE(f.ok());
    CHECK(f.error().code ==
          (std::string(s.file) == "turntable-scpi-nr3.yaml" ? Error::Code::kFatal : Error::Code::kRefused));
  }
}

TEST_CASE("per-axis status bits: 'moving' on one axis's bit ends a move early, any() of both waits for both",
          "[devices][command]") {
  // The datasheet's controller: bit 0 / 1 an axis moving, 2 / 3 an axis in position.
  const std::string base = R"(kind: turntable-command-set
name: datasheet-per-axis
terminators: {send: "\r", reply: "\r\n"}
reply_timeout_ms: 300
axes: {alpha: 1, beta: 2}
converters:
  angle: {type: decimal, decimals: 5, plus_sign: true}
  status: {type: hex, digits: 4}
  code: {type: integer, digits: 2}
bits:
  a_moving: {bit: 0, axis: alpha}
  b_moving: {bit: 1, axis: beta}
  a_in_position: {bit: 2, axis: alpha}
  b_in_position: {bit: 3, axis: beta}
status_flags:
  enabled: 4
  moving: MOVING
  in_position: all(a_in_position, b_in_position)
operations:
  enable: {send: "EN", reply: "OK"}
  move: {each_axis: true, send: "MA {axis} {angle}", reply: "OK"}
  stop: {send: "ST", reply: "OK"}
  read_encoders: {each_axis: true, send: "PA {axis}", reply: "PA{axis}={angle}"}
  read_status: {send: "SW", reply: "SW={status}"}
errors:
  - {reply: "ER {code} {text}", codes: {5: {text: busy, class: transient}}}
)";
  auto run = [&](const std::string& moving) {
    const std::string file = "/tmp/standcal-per-axis-" + std::to_string(::getpid()) + ".yaml";
    {
      std::string d = base;
      d.replace(d.find("MOVING"), 6, moving);
      std::ofstream(file) << d;
    }
    SimProcess sim("time_scale: 5\nseed: 3\nmodbus: {transport: tcp, port: 0}\ncommand: {description: " + file +
                   ", transport: tcp}\n");
    TurntableOptions o = TurntableOptions::FromYaml(
        config::Section::LoadString("turntable:\n  protocol: command\n  deadband_deg: 0.002\n  command:\n"
                                    "    description: " +
                                        file + "\n    tcp: {port: 1}\n",
                                    "test.yaml")
            .Child("turntable"));
    o.command.host = sim.command_host;
    o.command.port = sim.command_port;
    o.poll_interval_ms = 10;
    CommandTurntable tt(o);
    RequireOk(tt.Connect());
    RequireOk(tt.Enable());
    auto m = tt.MoveTo({1, 200});  // alpha arrives long before beta
    std::remove(file.c_str());
    return m;
  };
  auto right = run("any(a_moving, b_moving)");
  RequireOk(right);
  CHECK(right->attempts == 1);
  auto wrong = run("a_moving");  // the outer axis's bit alone
  const bool judged_early = !wrong.ok() || wrong->attempts > 1;
  CHECK(judged_early);
  if (!wrong.ok()) CHECK(wrong.error().code == Error::Code::kMissedTarget);
}

TEST_CASE("command sets: dropped replies, NAKs, garbled replies are survived as the Modbus path survives them",
          "[devices][command][faults]") {
  for (const Stand& s : {kStands[0], kStands[3]}) {
    INFO(s.file << " over " << s.transport);
    SimProcess sim(SimConfig(s));
    ModbusTurntable control = Control(sim);
    RequireOk(control.Connect());
    CommandTurntable tt(CommandOptionsFor(sim, s));
    RequireOk(tt.Connect());
    // A dropped reply: the request is sent again (description retries) and answered.
    RequireOk(control.WriteRegister(kKnobDrop, 1));
    RequireOk(tt.ReadStatus());
    CHECK(tt.Stats().errors == 1);
    CHECK_THAT(tt.Stats().last_error, Catch::Contains("no reply to"));
    // "Busy" (knob 102): where the description classes it transient
    // (addressed-bam32's NAK 2) it is asked again after a back-off and
    // answered; where it has no transient code (scpi-decimal) it is a
    // refusal with the controller's text. The next request works.
    RequireOk(control.WriteRegister(kKnobException, 1));
    auto r = tt.ReadAngles();
    uint64_t errors = 1;
    if (std::string(s.file) == "turntable-addressed-bam32.yaml") {
      RequireOk(r);
    } else {
      REQUIRE_FALSE(r.ok());
      CHECK(r.error().code == Error::Code::kRefused);
      CHECK_THAT(r.error().message, Catch::Contains("controller refused read_encoders"));
      ++errors;
    }
    RequireOk(tt.ReadAngles());
    // A garbled reply is retried.
    RequireOk(control.WriteRegister(kKnobCorrupt, 1));
    RequireOk(tt.ReadAngles());
    CHECK(tt.Stats().errors == ++errors);
    CHECK_THAT(tt.Stats().last_error, Catch::Contains("the reply to read_encoders") &&
                                          Catch::Contains("does not match the description") &&
                                          Catch::Contains(s.file) && Catch::Contains("<0xFF>"));
    // More lost replies in a row than retries: a timeout, then recovery.
    RequireOk(control.WriteRegister(kKnobDrop, 3));
    auto lost = tt.ReadStatus();
    REQUIRE_FALSE(lost.ok());
    CHECK(lost.error().code == Error::Code::kTimeout);
    RequireOk(tt.ReadStatus());
    // During a move the supervisor tolerates failed polls (max_poll_errors).
    RequireOk(tt.Enable());
    auto move = std::async(std::launch::async, [&] { return tt.MoveTo({30, 40}); });
    REQUIRE(WaitFor([&] {  // the control port sees the move start (it is never faulted)
      auto st = control.ReadStatus();
      return st.ok() && st->moving;
    }));
    RequireOk(control.WriteRegister(kKnobDrop, 2));
    auto m = move.get();
    RequireOk(m);
    CHECK(tt.Stats().errors >= errors + 5);
  }
}

TEST_CASE("command set over TCP: a slow reply and a dropped connection are reconnected", "[devices][command][faults]") {
  const Stand& s = kStands[0];
  SimProcess sim(SimConfig(s));
  ModbusTurntable control = Control(sim);
  RequireOk(control.Connect());
  CommandTurntable tt(CommandOptionsFor(sim, s));
  RequireOk(tt.Connect());
  // Replies later than the reply timeout: the late ones die with their connection.
  RequireOk(control.WriteRegister(kKnobDelayMs, 400));
  auto slow = tt.ReadAngles();
  REQUIRE_FALSE(slow.ok());
  CHECK(slow.error().code == Error::Code::kTimeout);
  RequireOk(control.WriteRegister(kKnobDelayMs, 0));
  RequireOk(tt.ReadAngles());
  CHECK(tt.Stats().reconnects >= 1);
  // The controller closes every connection and refuses new ones for 300 ms.
  const uint64_t before = tt.Stats().reconnects;
  RequireOk(control.WriteRegister(kKnobDisconnectMs, 300));
  // Every request is answered: a closed connection is made again (back-off 50, 100, 200 ms ...).
  REQUIRE(WaitFor([&] {
    RequireOk(tt.ReadStatus());
    return tt.Stats().reconnects > before;
  }));
  RequireOk(tt.ReadAngles());
}

TEST_CASE("command sets: e-stop, fault reset, a stalled axis is a miss, Stop() cancels a move",
          "[devices][command][faults]") {
  for (const Stand& s : {kStands[1], kStands[2]}) {
    INFO(s.file << " over " << s.transport);
    SimProcess sim(SimConfig(s));
    ModbusTurntable control = Control(sim);
    RequireOk(control.Connect());
    CommandTurntable tt(CommandOptionsFor(sim, s));
    RequireOk(tt.Connect());
    RequireOk(tt.Enable());
    RequireOk(control.WriteRegister(kKnobEstop, 1));
    auto m = tt.MoveTo({20, 20});
    REQUIRE_FALSE(m.ok());
    CHECK(m.error().code == Error::Code::kDeviceFault);
    CHECK_THAT(m.error().message, Catch::Contains("e-stop") && Catch::Contains("fault code 2: e-stop"));
    RequireOk(tt.ResetFault());
    RequireOk(tt.Enable());
    MoveAndCheck(tt, {20, 20}, tt.options());
    // A stalled axis: the controller says in position, the encoders do not.
    RequireOk(control.WriteRegister(kKnobStallMdeg, 50));
    auto miss = tt.MoveTo({60, 30});
    REQUIRE_FALSE(miss.ok());
    CHECK(miss.error().code == Error::Code::kMissedTarget);
    CHECK_THAT(miss.error().message, Catch::Contains("missed target after 3 attempts") && Catch::Contains("deadband"));
    RequireOk(control.WriteRegister(kKnobStallMdeg, 0));
    // Stop() from another thread ends a long move with kCancelled.
    auto move = std::async(std::launch::async, [&] { return tt.MoveTo({300, 200}); });
    REQUIRE(WaitFor([&] {
      auto st = tt.ReadStatus();
      return st.ok() && st->moving;
    }));
    RequireOk(tt.Stop());
    auto c = move.get();
    REQUIRE_FALSE(c.ok());
    CHECK(c.error().code == Error::Code::kCancelled);
  }
}

namespace {
std::string Num(double v) {
  std::ostringstream o;
  o.precision(12);
  o << v;
  return o.str();
}
struct Format {
  const char* file;
  double scale;  // m/s^2 per count, the simulator's and the driver's
};
const Format kFormats[] = {{"block-standcal-22.yaml", 1e-6},
                           {"block-binary24-crc16modbus.yaml", 2e-6},
                           {"block-ascii-nmea-mg.yaml", 9.80665e-3}};

BlockOptions BlockFor(const SimProcess& sim, const Format& f, double time_scale) {
  BlockOptions o = BlockOptions::FromYaml(config::Section::LoadString("block:\n  serial: {device: " + sim.block_device +
                                                                          ", transport: termios}\n"
                                                                          "  format: " +
                                                                          kDevices + "/" + f.file +
                                                                          "\n  scale: " + Num(f.scale) + "\n",
                                                                      "test.yaml")
                                              .Child("block"));
  o.time_scale = time_scale;
  return o;
}
std::vector<BlockSample> Collect(AccelerometerBlock& b, size_t want) {
  std::vector<BlockSample> out;
  const auto end = std::chrono::steady_clock::now() + 10s;
  while (out.size() < want && std::chrono::steady_clock::now() < end) RequireOk(b.Poll(out, 20ms));
  return out;
}
}  // namespace

TEST_CASE("every shipped block format: standsim's stream read by SerialBlock over a pty", "[devices][block]") {
  for (const Format& f : kFormats) {
    INFO(f.file);
    // Real time for the format without a counter: its gaps are judged on arrival times.
    const double ts = std::string(f.file).find("ascii") != std::string::npos ? 1 : 10;
    SimProcess sim("time_scale: " + Num(ts) + "\nseed: 5\nmodbus: {transport: tcp, port: 0}\nblock: {format: " +
                   kDevices + "/" + f.file + ", scale: " + Num(f.scale) + "}\n");
    ModbusTurntable control = Control(sim);
    RequireOk(control.Connect());
    auto block = MakeBlock(BlockFor(sim, f, ts));
    RequireOk(block->Open());
    block->Flush();
    auto samples = Collect(*block, 150);
    REQUIRE(samples.size() >= 150);
    // At rest at (0, 0) the block measures gravity: |f| = g within the errors.
    for (size_t k = 0; k < samples.size(); k += 10) {
      const auto& r = samples[k].reading;
      CHECK(std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) == Approx(9.81562).margin(0.1));
      CHECK(samples[k].temperature_c == Approx(24).margin(2));
    }
    for (size_t k = 1; k < samples.size(); ++k) CHECK(samples[k].counter - samples[k - 1].counter == 1);
    StreamStats st = block->Stats();
    CHECK(st.frames_bad_crc == 0);
    CHECK(st.samples_missing == 0);
    // Garbage between frames, 5 dropped samples, 3 corrupted frames.
    RequireOk(control.WriteRegister(kKnobGarbage, 200));
    RequireOk(control.WriteRegister(kKnobDropFrames, 5));
    RequireOk(control.WriteRegister(kKnobCorruptFrames, 3));
    samples = Collect(*block, static_cast<size_t>(150));
    REQUIRE(samples.size() >= 150);
    RequireOk(control.WriteRegister(kKnobGarbage, 0));
    // The lost samples count as missing once confirmed (a gap, or for the
    // line format a deficit lasting gap_confirm_s of arrival time).
    REQUIRE(WaitFor(
        [&] {
          std::vector<BlockSample> more;
          (void)block->Poll(more, 20ms);
          return block->Stats().samples_missing >= 8 && block->Stats().frames_bad_crc >= 3;
        },
        10s));
    st = block->Stats();
    CHECK(st.garbage_bytes > 0);
    CHECK(st.frames_bad_crc >= 3);
    // Random garbage may hit a frame; dropped and corrupted ones are 8.
    CHECK(st.samples_missing >= 8);
    CHECK(st.samples_missing <= 12);
    CHECK(st.frames_ok > 300);
  }
}

#endif  // STANDSIM_PATH
