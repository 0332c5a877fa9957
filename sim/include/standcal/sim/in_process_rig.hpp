#pragma once
// The simulated stand and block living in this process (hardware.backend:
// fake): the same Rig as standsim — exact model, stand dynamics, block
// stream, fault knobs and faults.schedule — stepped lazily to the caller's
// clock (× time_scale) whenever a device is asked something. With a
// VirtualWallClock nothing ever sleeps for real, so a calibration runs in
// the time the host needs to compute it, deterministically.
//
// It also stands in for the two wires: the Modbus link (knobs 100–104 and
// a restarting controller make requests time out, fail or be refused, as
// standsim's server would) and the block's serial line (a byte buffer the
// size of a pty's, which overflows when the reader falls behind, and which
// hangs up for block_port_gone_ms), one line per block on the fixture
// (SimOptions::Block(i)). InProcessTurntable and InProcessSerialLine (one per
// block) are the devices on top. One thread only.
#include <cstdint>
#include <memory>
#include <vector>

#include "standcal/common/clock.hpp"
#include "standcal/common/result.hpp"
#include "standcal/sim/rig.hpp"

namespace standcal::sim {

class InProcessRig {
 public:
  InProcessRig(const SimOptions& options, std::shared_ptr<WallClock> clock, double time_scale = 1.0);

  // Steps the physics to the clock's time; each block's bytes go to its line.
  void CatchUp();
  size_t BlockCount() const { return lines_.size(); }
  Rig& rig() { return rig_; }
  WallClock& clock() { return *clock_; }
  double time_scale() const { return scale_; }

  // ---- the Modbus link ----
  // One request/reply exchange as the controller's server would answer it:
  // waits the reply's latency on the clock (a delayed or dropped reply up to
  // response_timeout_s) and returns what the driver would see.
  Status Exchange(WallSeconds response_timeout, const char* what);

  // ---- the blocks' serial lines (`block` < BlockCount(); 0: the first) ----
  Status OpenLine(size_t block = 0);
  void CloseLine(size_t block = 0);
  bool LineOpen(size_t block = 0) const { return lines_.at(block).open; }
  // The line hung up since it was opened (block_port_gone_ms, every block's
  // line): closed by this.
  bool LineHungUp(size_t block = 0);
  size_t LineAvailable(size_t block = 0) const { return lines_.at(block).Available(); }
  size_t ReadLine(uint8_t* buf, size_t size, size_t block = 0);
  void DiscardLine(size_t block = 0);
  uint64_t line_bytes_lost(size_t block = 0) const { return lines_.at(block).bytes_lost; }

  static constexpr size_t kLineBufferBytes = 65536;  // a pty's buffer: more is lost
  static constexpr double kRequestLatencyS = 0.001;  // one Modbus exchange on a local link

 private:
  void OnOwnerFault(const OwnerFault& f);

  Rig rig_;
  std::shared_ptr<WallClock> clock_;
  double scale_;
  WallTime start_;
  WallTime link_down_until_{};
  WallTime line_gone_until_{};
  struct Line {
    bool open = false;
    bool hung_up = false;
    std::vector<uint8_t> bytes;
    size_t read = 0;
    uint64_t bytes_lost = 0;
    size_t Available() const { return bytes.size() - read; }
  };
  std::vector<Line> lines_;  // per block
  std::vector<std::vector<uint8_t>> step_bytes_;
};

}  // namespace standcal::sim
