#pragma once
// Options of the simulator (standsim), one struct per YAML section. Every
// struct has in-class defaults (the built-in "realistic" stand and block) and a
// Validate() that returns a Status (kInvalidArgument with the problem in words
// when not valid; standcal/common/result.hpp). Keys and units:
// docs/simulator.md.
//
// Units: small error angles (kappa, alpha_star, epsilon, dalpha, dbeta,
// vartheta) in radians, like the estimator's targets; large angles (mounting,
// speeds, encoder) in degrees as their key names say; accelerations in m/s².
#include <Eigen/Dense>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "standcal/common/result.hpp"
#include "standcal/config/section.hpp"
#include "standcal/drivers/block_format.hpp"
#include "standcal/drivers/command_set.hpp"

namespace standcal::sim {

enum class Transport { kTcp, kRtu };
const char* ToString(Transport t);

struct ModbusOptions {
  Transport transport = Transport::kTcp;
  int port = 0;  // TCP: 0 = any free port on 127.0.0.1
  int unit_id = 1;
  int baud = 115200;  // RTU: used for the inter-frame gap and the server's termios
  [[nodiscard]] Status Validate() const;
};

struct StandOptions {
  // True geometric errors, radians (MODEL.md §1, §8).
  double kappa = 3.0e-4;
  double alpha_star = -2.0e-4;
  double epsilon = 5.0e-4;
  double dalpha = 4.0e-4;
  double dbeta = -3.0e-4;
  // Motion: [outer α, inner β].
  std::array<double, 2> speed_deg_s{20.0, 30.0};
  std::array<double, 2> accel_deg_s2{40.0, 60.0};
  double overshoot = 0.1;                       // fractional overshoot of the position loop's step response
  double settle_time_s = 0.5;                   // 2 % settling time of that step response
  double encoder_noise_deg = 2e-5;              // white noise on each encoder read (1 σ)
  double encoder_resolution_deg = 1e-4;         // quantisation of the encoder reading
  double controller_window_deg = 1e-3;          // the controller's own in-position window
  double in_position_time_s = 0.05;             // time inside the window before "in position"
  std::array<double, 2> initial_deg{0.0, 0.0};  // encoder angles at start
  [[nodiscard]] Status Validate() const;
};

enum class GammaStructure { kLower, kSymmetric, kGeneral };
const char* ToString(GammaStructure s);

struct WarmupOptions {
  // Offset added to the readings that decays as exp(-t/tau_s) after start
  // (amplitude) and after each move ends (after_move), m/s² per accelerometer.
  Eigen::Vector3d amplitude{2e-3, -1.5e-3, 3e-3};
  Eigen::Vector3d after_move{0.0, 0.0, 0.0};
  double tau_s = 30.0;
  [[nodiscard]] Status Validate() const;
};

struct TemperatureOptions {
  // T(t) = initial_c + rise_c (1 - exp(-t / tau_s)), written to every frame.
  double initial_c = 24.0;
  double rise_c = 1.5;
  double tau_s = 600.0;
  [[nodiscard]] Status Validate() const;
};

struct BlockOptions {
  Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();        // nominal mounting, x_z = Q x_f
  Eigen::Vector3d gamma_plus{1.2e-3, -0.8e-3, 0.6e-3};    // Γ_pp⁺
  Eigen::Vector3d gamma_minus{1.1e-3, -0.7e-3, 0.75e-3};  // Γ_pp⁻
  // Off-diagonal Γ_pj (diagonal ignored); must match gamma_structure.
  Eigen::Matrix3d gamma_offdiag = (Eigen::Matrix3d() << 0, 0, 0,  //
                                   0.9e-3, 0, 0,                  //
                                   -1.1e-3, 0.7e-3, 0)
                                      .finished();
  GammaStructure gamma_structure = GammaStructure::kLower;
  Eigen::Vector3d vartheta{0.8e-3, -1.2e-3, 1.0e-3};  // mounting rotation, rad
  Eigen::Vector3d bias{0.012, -0.008, 0.015};         // Δf⁰, m/s²
  Eigen::Vector3d noise{1e-3, 1e-3, 1e-3};            // white noise per sample, m/s² (1 σ)
  double sample_rate_hz = 100.0;
  double scale = 1e-6;  // m/s² per count
  // How samples go on the wire (docs/protocols.md §4): today's 22-byte frame
  // by default, or any description EncodeSample can write.
  drivers::BlockFormat format = drivers::BlockFormat::Standard22();
  WarmupOptions warmup;
  Eigen::Vector3d drift{2e-6, -1e-6, 1.5e-6};  // slow linear drift, m/s² per s
  TemperatureOptions temperature;
  [[nodiscard]] Status Validate() const;
};

struct GravityOptions {
  double g = 9.81562;     // true local gravity, m/s²
  double g_model = 9.81;  // ĝ, the value the estimator uses
  [[nodiscard]] Status Validate() const;
};

// Fault knobs (docs/simulator.md, registers 100–119); values are the register
// values written at start. 0 = off.
struct FaultOptions {
  uint16_t response_delay_ms = 0;              // 100
  uint16_t drop_requests = 0;                  // 101
  uint16_t exception_replies = 0;              // 102
  uint16_t corrupt_crc = 0;                    // 103 (RTU)
  uint16_t disconnect_ms = 0;                  // 104 (TCP): refuse connections for N ms from start
  uint16_t stall_mdeg = 0;                     // 105
  uint16_t stall_axis = 0;                     // 106: 0 alpha, 1 beta
  bool estop = false;                          // 107
  bool drive_fault = false;                    // 108
  uint16_t vibration_ug = 0;                   // 109
  double vibration_until_s = 0;                // config only: vibration ends at this sim time (0 = never)
  uint16_t extra_drift_ug_s = 0;               // 110
  uint16_t garbage_bytes_s = 0;                // 111
  uint16_t drop_frames = 0;                    // 112
  uint16_t freeze_ms = 0;                      // 113
  uint16_t creep_mdeg_s = 0;                   // 114
  uint16_t offset_ug = 0;                      // 115
  uint16_t offset_next_position_ug = 0;        // 116
  uint16_t corrupt_frames = 0;                 // 117: the next N block frames fail their integrity check
  uint16_t adc_hold_next_position_ms = 0;      // 118
  uint16_t adc_saturate_next_position_ms = 0;  // 119
  uint16_t refuse_moves = 0;                   // 122 (command sets): the next N moves refused
  uint16_t fatal_replies = 0;                  // 123 (command sets): the next N requests answered "fatal"
  uint16_t bit_error_ppb = 0;                  // 124: bit errors per 10^9 bits on the block's line
  // Config only: knob writes at given sim times (faults.schedule), for
  // injecting a fault at a chosen moment of a run. `knob` is one of the keys
  // above (not vibration_until_s) or `block_port_gone_ms`: the block's serial
  // port disappears (its pty hangs up and the published path is removed) for
  // `value` wall-clock ms, then comes back at the same path; or
  // `controller_restart_ms`: the turntable controller restarts — its
  // connections drop and are refused for `value` wall-clock ms, and it comes
  // back with the axes stopped and not enabled (no fault).
  struct Scheduled {
    double at_s = 0;  // sim time
    std::string knob;
    uint16_t value = 0;
  };
  std::vector<Scheduled> schedule;    // sorted by at_s
  bool NeedsStableBlockPath() const;  // a scheduled block_port_gone_ms
  [[nodiscard]] Status Validate() const;
};

// `command:` — serve a command-set stand (docs/protocols.md §5) instead of
// the Modbus register map. The Modbus server keeps running as the
// simulator's control port (knob registers 100–139); the request knobs
// 100–104 then act on the command-set server.
struct CommandServerOptions {
  enum class Transport { kTcp, kPty };
  bool enabled = false;
  drivers::CommandSet set;
  Transport transport = Transport::kTcp;
  int port = 0;       // TCP on 127.0.0.1; 0 = any free port
  long address = -1;  // the stand's address; -1: the description's default
  long Address() const { return address >= 0 ? address : set.address ? *set.address : -1; }
  [[nodiscard]] Status Validate() const;
};

struct SimOptions {
  static constexpr size_t kMaxBlocks = 8;  // blocks on the one turntable's fixture
  uint64_t seed = 1;
  double time_scale = 1.0;  // sim seconds per wall second
  double physics_step_s = 1e-3;
  ModbusOptions modbus;
  StandOptions stand;
  // The blocks on the stand's fixture (`block:`, or `blocks:` a list): each
  // has its own mounting, errors, random streams and serial line; the stand
  // and its errors are shared. `block` is the first (the only one with
  // `block:`), `more_blocks` the others in the order of `blocks:`.
  BlockOptions block;
  std::vector<BlockOptions> more_blocks;
  GravityOptions gravity;
  FaultOptions faults;
  CommandServerOptions command;
  [[nodiscard]] Status Validate() const;

  size_t BlockCount() const { return 1 + more_blocks.size(); }
  // Block i (0 = `block`); i < BlockCount().
  const BlockOptions& Block(size_t i) const { return i == 0 ? block : more_blocks.at(i - 1); }
  BlockOptions& Block(size_t i) { return i == 0 ? block : more_blocks.at(i - 1); }
  // The seed of block i's random streams: block 0 keeps the single-block
  // seed (a one-block run is bit-identical to before `blocks:`), the others
  // are mixed from the seed and the index so no two blocks share a stream.
  uint64_t BlockSeed(size_t i) const;
  // The stand's random stream (encoder noise).
  uint64_t StandSeed() const { return seed * 2 + 1; }
};

// Parses the whole file's top level. Unknown keys, wrong types and values out
// of range throw config::ConfigError naming file, key and what is allowed;
// cross-field checks (Validate()) are reported the same way.
SimOptions LoadSimOptions(const config::Section& root);

// The fault knob register (100–116) of a `faults:` key; the schedule-only
// pseudo-knobs without a register: -1 `block_port_gone_ms`, -3
// `controller_restart_ms`; -2 for anything else.
int FaultKnobRegister(const std::string& key);
SimOptions LoadSimOptionsFile(const std::string& file);

}  // namespace standcal::sim
