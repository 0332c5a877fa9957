#pragma once
// The whole simulator: the stand and the block stepped in a physics thread at
// a fixed sim-time step (sim time = wall time × time_scale), a Modbus server
// (TCP on 127.0.0.1 or RTU on a pseudo-terminal) implementing the default
// register map of docs/protocols.md with the fault knobs 100–139, and each
// block's frame stream on its own pseudo-terminal.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "standcal/common/result.hpp"
#include "standcal/sim/block.hpp"
#include "standcal/sim/command_server.hpp"
#include "standcal/sim/endpoints.hpp"
#include "standcal/sim/exact_model.hpp"
#include "standcal/sim/options.hpp"

namespace standcal::sim {

struct ServerStats {
  uint64_t connections = 0;    // TCP connections accepted
  uint64_t requests = 0;       // requests received (any unit id)
  uint64_t replies = 0;        // normal replies sent
  uint64_t exceptions = 0;     // exception replies (injected or real)
  uint64_t dropped = 0;        // requests left unanswered (knob 101)
  uint64_t crc_corrupted = 0;  // RTU replies with a corrupted CRC (knob 103)
  uint64_t forced_disconnects = 0;
  uint64_t block_bytes_lost = 0;  // block bytes the pty could not take (nobody reading), every block's
  std::vector<uint64_t> block_bytes_lost_by_block;  // the same per block (empty: none lost)
  std::string last_rejection;                       // why the last command was rejected
};

// A consistent snapshot of the simulated state (for tests and logs).
struct SimSnapshot {
  double sim_time_s = 0;
  double alpha_encoder_deg = 0, beta_encoder_deg = 0;  // noise-free encoder-frame angles
  double alpha_velocity_deg_s = 0, beta_velocity_deg_s = 0;
  uint16_t status = 0, fault_code = 0;
  uint32_t block_counter = 0;            // the first block's
  BlockStreamStats block;                // the first block's
  std::vector<uint32_t> block_counters;  // every block's, SimOptions::Block() order
  std::vector<BlockStreamStats> blocks;
  ServerStats server;
  CommandServerStats command;  // zero unless a command set is served
};

class Simulator {
 public:
  explicit Simulator(SimOptions options);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  // Opens the endpoints and starts the threads; an error says which failed.
  Status Start();
  // Stops the threads and closes the endpoints (idempotent).
  void Stop();

  const Endpoints& endpoints() const;
  const SimOptions& options() const;
  // Block i's truth (the stand's errors and its own); default the first's.
  const Truth& truth(size_t block = 0) const;
  size_t BlockCount() const;
  SimSnapshot Snapshot() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace standcal::sim
