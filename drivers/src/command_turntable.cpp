#include "standcal/drivers/command_turntable.hpp"

#include "command_axis_controller.hpp"

namespace standcal::drivers {

CommandTurntable::CommandTurntable(TurntableOptions options) : CommandTurntable(std::move(options), nullptr) {}

CommandTurntable::CommandTurntable(TurntableOptions options, std::unique_ptr<ByteTransport> transport)
    : options_(std::move(options)),
      controller_(std::make_unique<CommandAxisController>(options_, std::move(transport))),
      motion_(*controller_, options_.Motion()) {}

CommandTurntable::~CommandTurntable() { Disconnect(); }

void CommandTurntable::SetAbortCheck(std::function<bool()> should_abort) { motion_.SetAbortCheck(std::move(should_abort)); }
std::string CommandTurntable::Describe() const { return controller_->Describe(); }
bool CommandTurntable::IsConnected() const { return controller_->IsConnected(); }
uint64_t CommandTurntable::StaleBytes() const { return controller_->StaleBytes(); }
IoStats CommandTurntable::Stats() const { return controller_->Stats(); }
void CommandTurntable::Disconnect() { controller_->Disconnect(); }
Status CommandTurntable::Connect() { return controller_->Connect(); }
Result<EncoderReading> CommandTurntable::ReadAngles() { return controller_->ReadAngles(); }
Result<TurntableStatus> CommandTurntable::ReadStatus() { return controller_->ReadStatus(); }
Status CommandTurntable::Enable() { return motion_.Enable(); }
Status CommandTurntable::Disable() { return motion_.Disable(); }
Status CommandTurntable::Stop() { return motion_.Stop(); }
Status CommandTurntable::ResetFault() { return motion_.ResetFault(); }
Status CommandTurntable::Home() { return motion_.Home(); }
Result<MoveReport> CommandTurntable::MoveTo(AnglePair target) { return motion_.MoveTo(target); }

}  // namespace standcal::drivers
