#pragma once
// CommandTurntable: a two-axis turntable whose controller speaks a vendor
// command set described in YAML (turntable.protocol: command,
// docs/protocols.md §5), over TCP or a serial line. Same motion semantics as
// ModbusTurntable (MotionSupervisor).
#include <functional>
#include <memory>
#include <string>

#include "standcal/drivers/motion_supervisor.hpp"
#include "standcal/drivers/serial_transport.hpp"
#include "standcal/drivers/turntable.hpp"
#include "standcal/drivers/turntable_options.hpp"

namespace standcal::drivers {

class CommandAxisController;

class CommandTurntable final : public Turntable {
 public:
  explicit CommandTurntable(TurntableOptions options);
  // With an explicit transport (options.command's link is then only descriptive).
  CommandTurntable(TurntableOptions options, std::unique_ptr<ByteTransport> transport);
  ~CommandTurntable() override;
  CommandTurntable(const CommandTurntable&) = delete;
  CommandTurntable& operator=(const CommandTurntable&) = delete;

  Status Connect() override;
  Status Enable() override;
  Result<MoveReport> MoveTo(AnglePair target) override;
  Result<EncoderReading> ReadAngles() override;
  Result<TurntableStatus> ReadStatus() override;
  // Sends the stop command. Safe from another thread during MoveTo, which then ends with kCancelled.
  Status Stop() override;
  Status ResetFault() override;
  IoStats Stats() const override;
  std::string Describe() const override;

  Status Disable();
  Status Home();
  void Disconnect();
  bool IsConnected() const;
  // Bytes that arrived unasked (late replies) and were discarded.
  uint64_t StaleBytes() const;

  // Cancellation hook, as ModbusTurntable::SetAbortCheck.
  void SetAbortCheck(std::function<bool()> should_abort);

  const TurntableOptions& options() const { return options_; }

 private:
  TurntableOptions options_;
  std::unique_ptr<CommandAxisController> controller_;
  MotionSupervisor motion_;
};

}  // namespace standcal::drivers
