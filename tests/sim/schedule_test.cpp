// faults.schedule: knob writes at chosen sim times, and block_port_gone_ms
// (the block's port hangs up and comes back at the same path).
#include <sys/stat.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <thread>

#include "standcal/config/section.hpp"
#include "standcal/sim/options.hpp"
#include "standcal/sim/simulator.hpp"
#include "standcal/sim/stand.hpp"

using namespace standcal;

namespace {
sim::SimOptions Load(const std::string& text) {
  return sim::LoadSimOptions(config::Section::LoadString(text, "s.yaml"));
}

// Polls until `done` or the deadline (seconds).
bool WaitFor(const std::function<bool()>& done, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return done();
}
}  // namespace

TEST_CASE("faults.schedule: parsed, validated, errors name the entry", "[sim][config]") {
  const auto o = Load(
      "faults:\n  schedule:\n    - {at_s: 1, knob: estop, value: 1}\n    - {at_s: 2.5, knob: block_port_gone_ms, "
      "value: 300}\n");
  REQUIRE(o.faults.schedule.size() == 2);
  CHECK(o.faults.schedule[1].knob == "block_port_gone_ms");
  CHECK(o.faults.schedule[1].value == 300);
  CHECK(o.faults.NeedsStableBlockPath());
  CHECK(sim::FaultKnobRegister("freeze_ms") == 113);
  CHECK(sim::FaultKnobRegister("block_port_gone_ms") == -1);
  CHECK(sim::FaultKnobRegister("nonsense") == -2);
  auto message = [](const std::string& text) {
    try {
      Load(text);
    } catch (const config::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(message("faults: {schedule: [{at_s: 1, knob: quake, value: 1}]}").find("faults.schedule[0].knob") !=
        std::string::npos);
  CHECK(message("faults: {schedule: [{at_s: 5, knob: estop, value: 1}, {at_s: 1, knob: estop, value: 1}]}")
            .find("sorted by at_s") != std::string::npos);
  CHECK(message("faults: {schedule: [{at_s: 1, knob: estop, value: 70000}]}").find("65535") != std::string::npos);
  CHECK(message("faults: {schedule: [{at_s: 1, knob: estop, value: 1, when: 2}]}").find("unknown key") !=
        std::string::npos);
  CHECK(message("faults: {schedule: 3}").find("must be a list") != std::string::npos);
}

TEST_CASE("faults.schedule: an e-stop trips at its sim time, the port goes and comes back at the same path", "[sim]") {
  auto o = Load(
      "time_scale: 100\nfaults:\n  schedule:\n    - {at_s: 2, knob: estop, value: 1}\n"
      "    - {at_s: 3, knob: block_port_gone_ms, value: 200}\n");
  sim::Simulator s(o);
  REQUIRE(s.Start().ok());
  const std::string path = s.endpoints().block_path;
  CHECK(path.rfind("/tmp/standsim-", 0) == 0);
  CHECK((s.Snapshot().status & sim::status_bits::kEstop) == 0);
  REQUIRE(WaitFor([&] { return (s.Snapshot().status & sim::status_bits::kEstop) != 0; }, 10));
  CHECK(s.Snapshot().sim_time_s >= 2.0);
  // Gone (the link removed), then back (the link again, to a pty).
  REQUIRE(WaitFor([&] { return !std::filesystem::exists(path); }, 10));
  REQUIRE(WaitFor([&] { return std::filesystem::exists(path); }, 10));
  CHECK(std::filesystem::canonical(path).string().rfind("/dev/pts/", 0) == 0);
  s.Stop();
  CHECK(!std::filesystem::exists(path));
}
