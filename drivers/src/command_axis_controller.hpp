#pragma once
// A turntable controller driven by a command set described in YAML
// (docs/protocols.md §5): one request/reply per operation over TCP or a
// serial line, with retries, reconnects and error replies. Internal to the
// drivers library; CommandTurntable puts the MotionSupervisor on top.
#include <functional>
#include <mutex>
#include <string>

#include "standcal/drivers/axis_controller.hpp"
#include "standcal/drivers/command_link.hpp"
#include "standcal/drivers/io_stats_recorder.hpp"
#include "standcal/drivers/turntable_options.hpp"

namespace standcal::drivers {

class CommandAxisController final : public AxisController {
 public:
  // With transport == nullptr the link is made from options.command (TCP or serial).
  CommandAxisController(const TurntableOptions& options, std::unique_ptr<ByteTransport> transport = nullptr);

  Status Connect() override;
  Status Command(MotionCommand command) override;
  Status CheckTarget(AnglePair target) const override;
  Status StartMove(AnglePair target) override;
  Result<ControllerState> ReadState() override;
  Result<EncoderReading> ReadAngles() override;
  Result<TurntableStatus> ReadStatus() override;
  bool ReportsEnabled() const override { return set_.StatusHasFlag("enabled"); }
  bool ReportsHomed() const override { return set_.StatusHasFlag("homed"); }
  std::string FaultCodeText(uint16_t code) const override;
  void SetAbortCheck(std::function<bool()> should_abort) override;
  IoStats Stats() const override { return stats_.Get(); }
  std::string Describe() const override { return describe_; }

  void Disconnect();
  bool IsConnected() const;
  uint64_t StaleBytes() const;

  // One operation: formats its command with `values` (and the address),
  // sends it, reads the reply. Retries a lost or garbled reply up to the
  // description's retries; an error reply is returned at once (kProtocol
  // with its text); anything else unexpected is kProtocol with the bytes.
  Result<TemplateValues> Request(CommandOp op, TemplateValues values);

 private:
  Status EnsureConnected();
  // After a lost or garbled reply nothing more from the old exchange may be
  // taken for the next reply: TCP starts a new connection, serial drains.
  void Recover();
  TurntableStatus DecodeStatusValues(const TemplateValues& v, const StatusBits& bits) const;
  Result<TurntableStatus> StatusRequest(CommandOp op, TemplateValues* values);

  const TurntableOptions o_;
  const CommandSet& set_;
  const long address_;
  const std::string describe_;
  mutable std::mutex io_mutex_;  // one request at a time
  CommandLink link_;
  bool ever_connected_ = false;
  std::function<bool()> should_abort_;
  IoStatsRecorder stats_;
};

}  // namespace standcal::drivers
