#pragma once
// The AxisController of a command set described in YAML (docs/protocols.md
// §5): each operation's exchanges over TCP or a serial line, with retries of
// lost and garbled replies, reconnects, error replies and the error queue,
// the transient back-off, and the faults told apart (link, protocol,
// refusal). Internal to the drivers library; CommandTurntable puts the
// MotionSupervisor on top.
#include <atomic>
#include <functional>
#include <mutex>
#include <optional>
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
  bool StartMoveWaitsForMotion() const override { return set_.op(CommandOp::kMove).AwaitsMotion(); }
  Result<ControllerState> ReadState() override;
  Result<EncoderReading> ReadAngles() override;
  Result<TurntableStatus> ReadStatus() override;
  bool ReportsEnabled() const override { return set_.StatusHasFlag("enabled"); }
  bool ReportsHomed() const override { return set_.StatusHasFlag("homed"); }
  std::string FaultCodeText(uint16_t code) const override;
  void SetAbortCheck(std::function<bool()> should_abort) override;
  void Interrupt() override { ++interrupts_; }
  IoStats Stats() const override { return stats_.Get(); }
  std::string Describe() const override { return describe_; }

  void Disconnect();
  bool IsConnected() const;
  uint64_t StaleBytes() const;

  // One operation: its exchanges in order, each formatted with `values` (and
  // the address), sent, its reply lines read and matched. The error codes:
  //   kTimeout / kIo / kNotConnected  the link (after the description's retries);
  //   kProtocol   a reply that matches neither the description nor an error
  //               reply (after the retries), with the file, operation and bytes;
  //   kRefused    an error reply / queue entry of class refused, its text;
  //   kBusy       a transient error that outlasted transient_retry;
  //   kFatal      an error of class fatal;
  //   kCancelled  an await_motion wait interrupted (Interrupt(), the abort hook).
  Result<TemplateValues> Request(CommandOp op, TemplateValues values);

 private:
  // An error the controller reported (inline or from its queue), classified.
  struct ControllerError {
    ErrorClass error_class = ErrorClass::kRefused;
    std::string text;   // "NAK code 3 (refused): not enabled"
    std::string reply;  // the bytes, for people
  };
  // What one exchange came to: values, a controller error, or a failure.
  struct Outcome {
    std::optional<Error> error;
    std::optional<ControllerError> refused;
    TemplateValues values;
  };
  Outcome Exchange(CommandOp op, const CommandExchange& e, const std::string& request, uint64_t interrupt_epoch);
  // Reads the error queue until it says "no error"; the first error read.
  Outcome ReadErrorQueue(const std::string& context);
  Status EnsureConnected();
  // After a lost or garbled reply nothing more from the old exchange may be
  // taken for the next reply: TCP starts a new connection, serial drains.
  void Recover();
  std::optional<ControllerError> MatchError(const std::string& line) const;
  bool AddressOk(const TemplateValues& v, std::string* why) const;
  TurntableStatus DecodeStatusValues(const TemplateValues& v, CommandOp op) const;
  Result<TurntableStatus> StatusRequest(CommandOp op, TemplateValues* values);

  const TurntableOptions o_;
  const CommandSet& set_;
  const long address_;
  const std::string describe_;
  mutable std::mutex io_mutex_;  // one request at a time
  CommandLink link_;
  bool ever_connected_ = false;
  std::function<bool()> should_abort_;
  std::atomic<uint64_t> interrupts_{0};
  IoStatsRecorder stats_;
};

}  // namespace standcal::drivers
