#include "standcal/daemon/hardware_options.hpp"

namespace standcal::daemon {

const char* ToString(Backend backend) {
  switch (backend) {
    case Backend::kReal: return "real";
    case Backend::kSimulated: return "simulated";
    case Backend::kFake: return "fake";
  }
  return "?";
}

HardwareOptions HardwareOptions::FromYaml(const config::Section& s) {
  s.RejectUnknownKeys({"backend", "standsim_path", "simulator"});
  HardwareOptions o;
  const std::string backend = s.Choice("backend", {"simulated", "real", "fake"}, "simulated");
  o.backend = backend == "real" ? Backend::kReal : backend == "fake" ? Backend::kFake : Backend::kSimulated;
  o.standsim_path = s.String("standsim_path", "");
  const config::Section sim_section = s.Child("simulator");
  if (sim_section.IsDefined()) {
    YAML::Emitter out;
    out << sim_section.node();
    o.simulator_yaml = std::string(out.c_str()) + "\n";
  }
  // Parsed here so that a bad simulator key is reported at start-up with its
  // full path (hardware.simulator.…), not by the child process later.
  o.simulator = sim::LoadSimOptions(sim_section);
  return o;
}

void FillSimulatedDeviceSections(const HardwareOptions& hardware, YAML::Node& turntable, YAML::Node& block) {
  if (!hardware.Simulated()) return;
  if (!turntable.IsMap()) turntable = YAML::Node(YAML::NodeType::Map);
  if (!block.IsMap()) block = YAML::Node(YAML::NodeType::Map);
  // Placeholders that pass validation: standsim's endpoints replace them
  // when it runs (hardware_simulated.cpp); the fake has no wire at all.
  const bool rtu = hardware.backend == Backend::kSimulated && hardware.simulator.modbus.transport == sim::Transport::kRtu;
  turntable["transport"] = rtu ? "rtu" : "tcp";
  if (rtu) turntable["rtu"]["device"] = "/dev/null";
  if (!block["serial"].IsMap()) block["serial"] = YAML::Node(YAML::NodeType::Map);
  block["serial"]["device"] = "/dev/null";
  block["sample_rate_hz"] = hardware.simulator.block.sample_rate_hz;
  block["scale"] = hardware.simulator.block.scale;
  block["unit"] = "m/s2";
}

std::string StandName(const HardwareOptions& hardware, const std::string& configured_stand) {
  switch (hardware.backend) {
    case Backend::kSimulated: return "standsim (simulated)";
    case Backend::kFake: return "in-process fake stand (simulated)";
    case Backend::kReal: break;
  }
  return configured_stand;
}

}  // namespace standcal::daemon
