#pragma once
// CommandTurntable: a two-axis turntable whose controller speaks a vendor
// command set described in YAML (turntable.protocol: command,
// docs/protocols.md §5), over TCP or a serial line. Same motion semantics as
// ModbusTurntable (SupervisedTurntable: the shared MotionSupervisor).
#include <cstdint>
#include <memory>

#include "standcal/drivers/serial_transport.hpp"
#include "standcal/drivers/supervised_turntable.hpp"
#include "standcal/drivers/turntable_options.hpp"

namespace standcal::drivers {

class CommandAxisController;

class CommandTurntable final : public SupervisedTurntable {
 public:
  explicit CommandTurntable(TurntableOptions options);
  // With an explicit transport (options.command's link is then only descriptive).
  CommandTurntable(TurntableOptions options, std::unique_ptr<ByteTransport> transport);
  ~CommandTurntable() override;

  void Disconnect();
  bool IsConnected() const;
  // Bytes that arrived unasked (late replies) and were discarded.
  uint64_t StaleBytes() const;

  const TurntableOptions& options() const { return options_; }

 private:
  CommandTurntable(TurntableOptions options, CommandAxisController* controller);
  TurntableOptions options_;
  CommandAxisController* command_;  // owned by SupervisedTurntable
};

}  // namespace standcal::drivers
