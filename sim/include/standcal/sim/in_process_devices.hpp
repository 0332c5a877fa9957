#pragma once
// The devices of the in-process fake stand (in_process_rig.hpp), behind the
// drivers' interfaces, so the run loop cannot tell them from hardware:
//  * InProcessTurntable — drivers::Turntable with the controller semantics of
//    docs/protocols.md §1 (enable, move with deadband and re-commands, a miss
//    with the numbers, faults, e-stop, stop), polled on the rig's clock;
//  * InProcessSerialLine — a drivers::ByteTransport carrying the block's
//    frame stream (docs/protocols.md §2), read by the real block driver
//    (drivers::MakeBlock), so garbled frames, dropped frames, a frozen stream
//    and a port that hangs up go through the same parser as on a pty.
#include <functional>
#include <memory>
#include <string>

#include "standcal/drivers/modbus_turntable.hpp"
#include "standcal/drivers/serial_transport.hpp"
#include "standcal/drivers/turntable.hpp"
#include "standcal/sim/in_process_rig.hpp"

namespace standcal::sim {

class InProcessTurntable final : public drivers::Turntable {
 public:
  // Uses the motion and timing keys of `options` (deadband, retries,
  // timeouts, polling); the wire keys do not apply.
  InProcessTurntable(std::shared_ptr<InProcessRig> rig, drivers::TurntableOptions options);

  Status Connect() override;
  Status Enable() override;
  Result<drivers::MoveReport> MoveTo(drivers::AnglePair target) override;
  Result<drivers::EncoderReading> ReadAngles() override;
  Result<drivers::TurntableStatus> ReadStatus() override;
  Status Stop() override;
  Status ResetFault() override;
  drivers::IoStats Stats() const override { return stats_; }
  std::string Describe() const override { return "in-process fake stand (simulated, virtual time)"; }
  void SetAbortCheck(std::function<bool()> should_abort) override { should_abort_ = std::move(should_abort); }

 private:
  Status Exchange(const char* what);  // one request, counted in the stats
  Status Command(uint16_t code, const char* name);
  Result<drivers::TurntableStatus> WaitStatus(const char* what,
                                              const std::function<bool(const drivers::TurntableStatus&)>& done);
  bool Aborted() const { return should_abort_ && should_abort_(); }
  drivers::AnglePair Encoders();

  std::shared_ptr<InProcessRig> rig_;
  drivers::TurntableOptions o_;
  std::function<bool()> should_abort_;
  drivers::IoStats stats_;
};

// Block `block`'s line (0: the first; < rig->BlockCount()): one
// InProcessSerialLine per block on the fixture, each under its own
// drivers::MakeBlock.
class InProcessSerialLine final : public drivers::ByteTransport {
 public:
  explicit InProcessSerialLine(std::shared_ptr<InProcessRig> rig, size_t block = 0)
      : rig_(std::move(rig)), block_(block) {}
  Status Open() override { return rig_->OpenLine(block_); }
  void Close() override { rig_->CloseLine(block_); }
  bool IsOpen() const override { return rig_->LineOpen(block_); }
  Result<size_t> Read(uint8_t* buf, size_t size, std::chrono::milliseconds timeout) override;
  Status Write(const uint8_t* buf, size_t size, std::chrono::milliseconds timeout) override;
  Status Flush() override;
  std::string Describe() const override {
    return block_ == 0 ? "in-process serial line (fake block)"
                       : "in-process serial line (fake block " + std::to_string(block_) + ")";
  }
  std::string OpenedPath() const override {
    return !IsOpen() ? "" : block_ == 0 ? "in-process" : "in-process-" + std::to_string(block_);
  }
  size_t block() const { return block_; }

 private:
  std::shared_ptr<InProcessRig> rig_;
  size_t block_ = 0;
};

}  // namespace standcal::sim
