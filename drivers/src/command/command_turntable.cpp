#include "standcal/drivers/command_turntable.hpp"

#include "command_axis_controller.hpp"

namespace standcal::drivers {

CommandTurntable::CommandTurntable(TurntableOptions options)
    : CommandTurntable(std::move(options), std::unique_ptr<ByteTransport>()) {}

CommandTurntable::CommandTurntable(TurntableOptions options, std::unique_ptr<ByteTransport> transport)
    : CommandTurntable(options, new CommandAxisController(options, std::move(transport))) {}

// `controller` is owned by SupervisedTurntable from here on.
CommandTurntable::CommandTurntable(TurntableOptions options, CommandAxisController* controller)
    : SupervisedTurntable(std::unique_ptr<AxisController>(controller), options.Motion()),
      options_(std::move(options)),
      command_(controller) {}

CommandTurntable::~CommandTurntable() { Disconnect(); }

void CommandTurntable::Disconnect() { command_->Disconnect(); }
bool CommandTurntable::IsConnected() const { return command_->IsConnected(); }
uint64_t CommandTurntable::StaleBytes() const { return command_->StaleBytes(); }

}  // namespace standcal::drivers
