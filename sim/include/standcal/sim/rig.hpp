#pragma once
// The simulated stand and its blocks (1 to SimOptions::kMaxBlocks on the one
// fixture, each with its own errors and stream) stepped together in sim time: the physics of
// docs/simulator.md, the fault knobs 105–119 that act on it, and
// faults.schedule. Shared by standsim (Simulator, which adds the Modbus
// server and the ptys around it) and the in-process devices
// (in_process_rig.hpp), so both use the same exact model and dynamics.
// Pure computation stepped by its owner; not thread-safe.
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "standcal/sim/block.hpp"
#include "standcal/sim/exact_model.hpp"
#include "standcal/sim/options.hpp"
#include "standcal/sim/registers.hpp"
#include "standcal/sim/stand.hpp"

namespace standcal::sim {

// A fault the rig does not model itself, for its owner: the link knobs
// 100–104 (the knob value is also kept in knobs()) and the schedule's
// pseudo-knobs block_port_gone_ms (register -1) and controller_restart_ms
// (register -3; the rig has already restarted the stand).
struct OwnerFault {
  int reg = 0;
  uint16_t value = 0;
};

class Rig {
 public:
  explicit Rig(const SimOptions& options);

  // Writes the `faults:` values configured at start (before the first step).
  void ApplyStartFaults();
  // Steps the physics while sim time < t_s (at most max_steps steps), with
  // every due faults.schedule entry; block i's bytes are appended to
  // outs[i] (resized to BlockCount()). Returns the steps taken.
  uint64_t AdvanceTo(double t_s, std::vector<std::vector<uint8_t>>& outs, uint64_t max_steps = UINT64_MAX);
  // The same with the first block's bytes appended to `out` (the other
  // blocks' bytes are dropped: for owners of one line).
  uint64_t AdvanceTo(double t_s, std::vector<uint8_t>& out, uint64_t max_steps = UINT64_MAX);
  // A knob register (100–119) written: effects on the stand and the blocks
  // here (the block knobs 109–119 and 124 act on every block), link knobs
  // passed to the owner's handler.
  void ApplyKnob(int reg, uint16_t value);
  void SetOwnerFaultHandler(std::function<void(const OwnerFault&)> handler) { owner_ = std::move(handler); }

  double time_s() const { return t_; }
  uint64_t steps() const { return steps_; }
  // Sim time of step n (steps are multiples of physics_step_s).
  double StepTime(uint64_t n) const { return double(n) * o_.physics_step_s; }
  const SimOptions& options() const { return o_; }
  size_t BlockCount() const { return streams_.size(); }
  // Block i's true errors (the stand's and its own), truth and stream; without
  // an index, the first block's.
  const TrueErrors& errors(size_t block = 0) const { return errors_.at(block); }
  const Truth& truth(size_t block = 0) const { return truths_.at(block); }
  Stand& stand() { return stand_; }
  const Stand& stand() const { return stand_; }
  BlockStream& stream(size_t block = 0) { return streams_.at(block); }
  const BlockStream& stream(size_t block = 0) const { return streams_.at(block); }
  // The knob registers' values (counters like drop_requests are decremented by the owner).
  std::array<uint16_t, reg::kMapSize>& knobs() { return knobs_; }
  const std::array<uint16_t, reg::kMapSize>& knobs() const { return knobs_; }

 private:
  void Step(std::vector<std::vector<uint8_t>>& outs);
  void ApplyDueSchedule();

  SimOptions o_;
  std::vector<TrueErrors> errors_;  // per block
  std::vector<Truth> truths_;       // per block
  Stand stand_;
  std::vector<BlockStream> streams_;            // per block
  std::vector<std::vector<uint8_t>> one_line_;  // AdvanceTo(t, out): every block's bytes
  double t_ = 0;
  uint64_t steps_ = 0;
  uint64_t moves_seen_ = 0;
  size_t next_scheduled_ = 0;
  std::array<uint16_t, reg::kMapSize> knobs_{};
  std::function<void(const OwnerFault&)> owner_;
};

}  // namespace standcal::sim
