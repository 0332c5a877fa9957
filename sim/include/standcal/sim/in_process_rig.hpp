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
// hangs up for block_port_gone_ms). InProcessTurntable and
// InProcessSerialLine are the devices on top. One thread only.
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

  // Steps the physics to the clock's time; block bytes go to the line.
  void CatchUp();
  Rig& rig() { return rig_; }
  WallClock& clock() { return *clock_; }
  double time_scale() const { return scale_; }

  // ---- the Modbus link ----
  // One request/reply exchange as the controller's server would answer it:
  // waits the reply's latency on the clock (a delayed or dropped reply up to
  // response_timeout_s) and returns what the driver would see.
  Status Exchange(WallSeconds response_timeout, const char* what);

  // ---- the block's serial line ----
  Status OpenLine();
  void CloseLine();
  bool LineOpen() const { return line_open_; }
  // The line hung up since it was opened (block_port_gone_ms): closed by this.
  bool LineHungUp();
  size_t LineAvailable() const { return line_.size() - line_read_; }
  size_t ReadLine(uint8_t* buf, size_t size);
  void DiscardLine();
  uint64_t line_bytes_lost() const { return line_bytes_lost_; }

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
  bool line_open_ = false;
  bool line_hung_up_ = false;
  std::vector<uint8_t> step_bytes_;
  std::vector<uint8_t> line_;
  size_t line_read_ = 0;
  uint64_t line_bytes_lost_ = 0;
};

}  // namespace standcal::sim
