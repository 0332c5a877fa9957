#include "standcal/settings/hardware_options.hpp"

#include <filesystem>

#include "standcal/drivers/turntable_options.hpp"

namespace standcal::settings {

const char* ToString(Backend backend) {
  switch (backend) {
    case Backend::kReal:
      return "real";
    case Backend::kSimulated:
      return "simulated";
    case Backend::kFake:
      return "fake";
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

void FillSimulatedDeviceSections(const HardwareOptions& hardware, const std::string& file, YAML::Node& turntable,
                                 YAML::Node& block, size_t block_index) {
  if (!hardware.Simulated()) return;
  if (!turntable.IsMap()) turntable = YAML::Node(YAML::NodeType::Map);
  if (!block.IsMap()) block = YAML::Node(YAML::NodeType::Map);
  // Placeholders that pass validation: standsim's endpoints replace them
  // when it runs (hardware_simulated.cpp); the fake has no wire at all.
  const auto protocol = drivers::TurntableOptions::ProtocolFromYaml(config::Section(file, "turntable", turntable));
  if (protocol == drivers::TurntableProtocol::kCommand && turntable["command"].IsMap()) {
    YAML::Node command = turntable["command"];
    const bool pty = hardware.backend == Backend::kSimulated && hardware.simulator.command.enabled &&
                     hardware.simulator.command.transport == sim::CommandServerOptions::Transport::kPty;
    command.remove("tcp");
    command.remove("serial");
    command["transport"] = pty ? "serial" : "tcp";
    if (pty) {
      command["serial"]["device"] = "/dev/null";
    } else {
      command["tcp"]["host"] = "127.0.0.1";
      command["tcp"]["port"] = 1;
    }
  } else if (protocol == drivers::TurntableProtocol::kModbus) {
    const bool rtu =
        hardware.backend == Backend::kSimulated && hardware.simulator.modbus.transport == sim::Transport::kRtu;
    turntable["transport"] = rtu ? "rtu" : "tcp";
    if (rtu) turntable["rtu"]["device"] = "/dev/null";
  }
  if (!block["serial"].IsMap()) block["serial"] = YAML::Node(YAML::NodeType::Map);
  block["serial"]["device"] = "/dev/null";
  // Block i streams what the simulator's block i does (its own rate and scale).
  const sim::BlockOptions& simulated =
      hardware.simulator.Block(block_index < hardware.simulator.BlockCount() ? block_index : 0);
  block["sample_rate_hz"] = simulated.sample_rate_hz;
  block["scale"] = simulated.scale;
  block["unit"] = "m/s2";
}

namespace {
// A description key's value for a copy read from another folder: a relative
// path that names a file next to the configuration (as
// drivers::LoadDescriptionFile resolves it) made absolute; a built-in name or
// an inline mapping as it is.
YAML::Node PortableDescription(const config::Section& parent, const std::string& key) {
  namespace fs = std::filesystem;
  YAML::Node n = YAML::Clone(parent.node()[key]);
  if (!n.IsScalar()) return n;
  fs::path p(n.as<std::string>());
  std::error_code ec;
  if (p.is_relative()) {
    const fs::path cfg(parent.file());
    if (cfg.has_parent_path() && fs::is_regular_file(cfg, ec)) p = cfg.parent_path() / p;
  }
  if (!fs::is_regular_file(p, ec)) return n;  // a built-in name ("standcal-22")
  return YAML::Node(fs::absolute(p, ec).lexically_normal().string());
}
}  // namespace

void ServeConfiguredDevices(HardwareOptions& hardware, const config::Section& turntable, const config::Section& block) {
  ServeConfiguredDevices(hardware, turntable, std::vector<config::Section>{block});
}

void ServeConfiguredDevices(HardwareOptions& hardware, const config::Section& turntable,
                            const std::vector<config::Section>& blocks) {
  if (!hardware.Simulated()) return;
  YAML::Node sim =
      hardware.simulator_yaml.empty() ? YAML::Node(YAML::NodeType::Map) : YAML::Load(hardware.simulator_yaml);
  if (!sim.IsMap()) sim = YAML::Node(YAML::NodeType::Map);
  bool changed = false;
  if (drivers::TurntableOptions::ProtocolFromYaml(turntable) == drivers::TurntableProtocol::kCommand) {
    const config::Section command = turntable.Child("command");
    if (!sim["command"].IsMap()) sim["command"] = YAML::Node(YAML::NodeType::Map);
    YAML::Node served = sim["command"];
    if (!served["description"]) {
      served["description"] = PortableDescription(command, "description");
      changed = true;
    }
    if (!served["address"] && command.Has("address")) {
      served["address"] = YAML::Clone(command.node()["address"]);
      changed = true;
    }
  }
  // Each simulated block streams its own block's format: with
  // hardware.simulator.blocks entry i serves blocks[i], with the single
  // hardware.simulator.block the first block.
  const bool list = sim["blocks"].IsSequence();
  for (size_t i = 0; i < blocks.size(); ++i) {
    if (!blocks[i].Has("format")) continue;
    YAML::Node served;
    if (list) {
      if (i >= sim["blocks"].size() || !sim["blocks"][i].IsMap()) continue;
      served = sim["blocks"][i];
    } else {
      if (i > 0) break;
      if (!sim["block"].IsMap()) sim["block"] = YAML::Node(YAML::NodeType::Map);
      served = sim["block"];
    }
    if (!served["format"]) {
      served["format"] = PortableDescription(blocks[i], "format");
      changed = true;
    }
  }
  if (!changed) return;
  YAML::Emitter out;
  out << sim;
  hardware.simulator_yaml = std::string(out.c_str()) + "\n";
  hardware.simulator = sim::LoadSimOptions(config::Section(turntable.file(), "hardware.simulator", sim));
}

std::string StandName(const HardwareOptions& hardware, const std::string& configured_stand) {
  switch (hardware.backend) {
    case Backend::kSimulated:
      return "standsim (simulated)";
    case Backend::kFake:
      return "in-process fake stand (simulated)";
    case Backend::kReal:
      break;
  }
  return configured_stand;
}

}  // namespace standcal::settings
