#pragma once
// The short runs the fault tests use, and how faults are put into them
// (faults.schedule of docs/simulator.md): shared by the fault campaign and
// its e2e subset (fault_injection.hpp) and the in-process run-loop tests
// (runloop_util.hpp).
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <string>
#include <vector>

namespace fi {

// One scheduled knob write.
struct Knob {
  double at_s;
  std::string knob;
  int value;
};

// config/demo.yaml made short: a 20° grid (52 positions), 4 s dwell, 1 s settle.
inline YAML::Node ShortRunConfig() {
  YAML::Node c = YAML::LoadFile(std::string(STANDCAL_SOURCE_DIR) + "/config/demo.yaml");
  c["grid"]["alpha"] = std::vector<double>{0, 360, 20};
  c["grid"]["beta"] = std::vector<double>{0, 360, 20};
  c["run"]["dwell_s"] = 4.0;
  c["run"]["settle_time_s"] = 1.0;
  c["turntable"]["response_timeout_s"] = 0.5;
  // The per-target union's 52 positions (a run's default is the joint plan):
  // the fault schedules (kRunSimSeconds) are laid out over that run's length.
  c["plan"]["joint"] = false;
  return c;
}

// The daemon's block settle (run.block_settle_*) as a lab would set it for a
// block whose warm-up, re-triggered by every move, has τ of at most 8 s (the
// warm-up rows of the campaign): 5 τ dropped, then 10 s windows until two
// consecutive means agree to within 0.25 σ·ĝ (σ·ĝ = 2e-5 · 9.81 m/s²); a
// block still changing after 150 s fails the attempt. The daemon is not told
// the simulated τ: runs with τ up to 20 s (slow-warm-up) use the same settings.
inline void BlockSettleForWarmup(YAML::Node& c) {
  c["run"]["block_settle_min_s"] = 40.0;
  c["run"]["block_settle_window_s"] = 10.0;
  c["run"]["block_settle_max_change_sigma"] = 0.25;
  c["run"]["block_settle_timeout_s"] = 150.0;
}

// The stand driven through the command set config/devices/`file` (served by
// standsim from the same description) instead of the Modbus register map.
inline void UseCommandSet(YAML::Node& c, const std::string& file) {
  c["turntable"]["protocol"] = "command";
  c["turntable"].remove("response_timeout_s");  // a Modbus key: a command set has its own timeouts
  c["turntable"]["command"]["description"] = std::string(STANDCAL_SOURCE_DIR) + "/config/devices/" + file;
}

inline void Schedule(YAML::Node& c, std::vector<Knob> knobs) {
  std::sort(knobs.begin(), knobs.end(), [](const Knob& a, const Knob& b) { return a.at_s < b.at_s; });
  YAML::Node list(YAML::NodeType::Sequence);
  for (const auto& k : knobs) {
    YAML::Node e;
    e["at_s"] = k.at_s;
    e["knob"] = k.knob;
    e["value"] = k.value;
    list.push_back(e);
  }
  c["hardware"]["simulator"]["faults"]["schedule"] = list;
}

}  // namespace fi
