// The in-process fake stand and block (sim/in_process_*.hpp): the same Rig as
// standsim on a virtual clock, behind the drivers' interfaces.
#include <catch2/catch.hpp>

#include <chrono>

#include "standcal/common/virtual_clock.hpp"
#include "standcal/drivers/factory.hpp"
#include "standcal/sim/in_process_devices.hpp"
#include "standcal/sim/simulator.hpp"

using namespace standcal;
using namespace standcal::sim;
using Catch::Contains;

namespace {
struct Fake {
  explicit Fake(SimOptions o = {})
      : clock(std::make_shared<VirtualWallClock>()), rig(std::make_shared<InProcessRig>(o, clock)) {
    drivers::TurntableOptions t;
    t.deadband_deg = 0.002;
    t.response_timeout_s = 0.5;
    turntable = std::make_unique<InProcessTurntable>(rig, t);
    drivers::BlockOptions b;
    b.serial.device = "in-process";
    b.sample_rate_hz = o.block.sample_rate_hz;
    b.scale = o.block.scale;
    block = drivers::MakeBlock(b, std::make_unique<InProcessSerialLine>(rig));
  }
  std::shared_ptr<VirtualWallClock> clock;
  std::shared_ptr<InProcessRig> rig;
  std::unique_ptr<InProcessTurntable> turntable;
  std::unique_ptr<drivers::AccelerometerBlock> block;
};
}  // namespace

TEST_CASE("in-process turntable: moves end inside the deadband, in the stand's time, without real sleeping",
          "[sim][inprocess]") {
  Fake f;
  REQUIRE(f.turntable->Connect().ok());
  REQUIRE(f.turntable->Enable().ok());
  const auto wall0 = std::chrono::steady_clock::now();
  for (double a : {90.0, 270.0, 359.0, 0.5}) {
    const double t0 = f.clock->Elapsed().count();
    auto m = f.turntable->MoveTo({a, 180 - a / 4});
    INFO(a << ": " << (m.ok() ? "" : m.error().message));
    REQUIRE(m.ok());
    CHECK(std::abs(drivers::AngleErrorDeg(m->reached.angles.alpha_deg, a)) <= 0.002);
    CHECK(f.clock->Elapsed().count() - t0 > 1.0);  // the trapezoidal profile takes seconds of stand time
  }
  CHECK(f.clock->Elapsed().count() > 20);
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count() < 2.0);
}

TEST_CASE(
    "in-process turntable: a stall is a missed target with the numbers, an e-stop a device fault, a drive fault resets",
    "[sim][inprocess]") {
  Fake f;
  REQUIRE(f.turntable->Connect().ok());
  REQUIRE(f.turntable->Enable().ok());
  f.rig->rig().ApplyKnob(reg::kStallAxis, 1);
  f.rig->rig().ApplyKnob(reg::kStallMdeg, 100);
  auto miss = f.turntable->MoveTo({30, 40});
  REQUIRE_FALSE(miss.ok());
  CHECK(miss.error().code == Error::Code::kMissedTarget);
  CHECK_THAT(miss.error().message, Contains("missed target after 3 attempts") && Contains("deadband"));
  f.rig->rig().ApplyKnob(reg::kStallMdeg, 0);
  REQUIRE(f.turntable->MoveTo({30, 40}).ok());
  f.rig->rig().ApplyKnob(reg::kDriveFault, 1);
  auto fault = f.turntable->MoveTo({50, 40});
  REQUIRE_FALSE(fault.ok());
  CHECK(fault.error().code == Error::Code::kDeviceFault);
  REQUIRE(f.turntable->ResetFault().ok());
  REQUIRE(f.turntable->Enable().ok());
  REQUIRE(f.turntable->MoveTo({50, 40}).ok());
  f.rig->rig().ApplyKnob(reg::kEstop, 1);
  auto estop = f.turntable->ReadStatus();
  REQUIRE(estop.ok());
  CHECK(estop->estop);
  CHECK(f.turntable->MoveTo({60, 40}).error().code == Error::Code::kDeviceFault);
}

TEST_CASE("in-process link: dropped, exception and refused requests are the errors a Modbus driver reports",
          "[sim][inprocess]") {
  Fake f;
  REQUIRE(f.turntable->Connect().ok());
  f.rig->rig().ApplyKnob(reg::kDropRequests, 1);
  const double t0 = f.clock->Elapsed().count();
  auto r = f.turntable->ReadAngles();
  CHECK(r.error().code == Error::Code::kTimeout);
  CHECK(f.clock->Elapsed().count() - t0 == Approx(0.5));  // the response timeout, on the virtual clock
  f.rig->rig().ApplyKnob(reg::kExceptionReplies, 1);
  CHECK(f.turntable->ReadAngles().error().code == Error::Code::kBusy);  // Modbus 0x04 server device failure
  f.rig->rig().ApplyKnob(reg::kDisconnectMs, 1000);
  CHECK(f.turntable->ReadAngles().error().code == Error::Code::kNotConnected);
  f.clock->Advance(WallSeconds(1.0));
  CHECK(f.turntable->ReadAngles().ok());
  CHECK(f.turntable->Stats().errors == 3);
}

TEST_CASE("in-process block: consecutive frames at the sample rate through the real parser, faults as on a pty",
          "[sim][inprocess]") {
  Fake f;
  REQUIRE(f.block->Open().ok());
  std::vector<drivers::BlockSample> samples;
  while (f.clock->Elapsed().count() < 2.0) REQUIRE(f.block->Poll(samples, std::chrono::milliseconds(5)).ok());
  CHECK(samples.size() == Approx(200).margin(2));
  for (size_t k = 1; k < samples.size(); ++k) REQUIRE(samples[k].counter == samples[k - 1].counter + 1);
  // Readings: the exact model at the start position (α̃ = β̃ = 0), as standsim's.
  const Eigen::Vector3d expect = ExactReading(f.rig->rig().errors(), 0, 0);
  CHECK(samples.back().reading[2] == Approx(expect(2)).margin(0.01));
  f.rig->rig().ApplyKnob(reg::kDropFrames, 20);
  f.rig->rig().ApplyKnob(reg::kGarbageBytesS, 2000);
  while (f.clock->Elapsed().count() < 4.0) REQUIRE(f.block->Poll(samples, std::chrono::milliseconds(5)).ok());
  CHECK(f.block->Stats().samples_missing == 20);
  CHECK(f.block->Stats().garbage_bytes > 1000);
}

TEST_CASE("in-process block: a port that goes away hangs up and cannot be opened until it is back",
          "[sim][inprocess]") {
  SimOptions o;
  o.faults.schedule.push_back({1.0, "block_port_gone_ms", 1500});
  Fake f(o);
  REQUIRE(f.block->Open().ok());
  std::vector<drivers::BlockSample> samples;
  Status s = OkStatus();
  while (s.ok() && f.clock->Elapsed().count() < 2.0) s = f.block->Poll(samples, std::chrono::milliseconds(5));
  REQUIRE_FALSE(s.ok());
  CHECK_THAT(s.error().message, Contains("hang-up"));
  f.block->Close();
  CHECK_FALSE(f.block->Open().ok());
  f.clock->Advance(WallSeconds(1.6));
  CHECK(f.block->Open().ok());
}

TEST_CASE("the in-process rig and standsim compute the same truth from the same options", "[sim][inprocess]") {
  SimOptions o;
  o.seed = 11;
  Simulator standsim(o);
  Fake f(o);
  CHECK((standsim.truth().x - f.rig->rig().truth().x).norm() == 0);
}
