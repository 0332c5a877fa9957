#include "standcal/drivers/supervised_turntable.hpp"

namespace standcal::drivers {

SupervisedTurntable::SupervisedTurntable(std::unique_ptr<AxisController> controller, MotionOptions motion)
    : controller_(std::move(controller)), motion_(*controller_, motion) {}

void SupervisedTurntable::SetAbortCheck(std::function<bool()> should_abort) {
  motion_.SetAbortCheck(std::move(should_abort));
}
std::string SupervisedTurntable::Describe() const { return controller_->Describe(); }
IoStats SupervisedTurntable::Stats() const { return controller_->Stats(); }
Status SupervisedTurntable::Connect() { return controller_->Connect(); }
Result<EncoderReading> SupervisedTurntable::ReadAngles() { return controller_->ReadAngles(); }
Result<TurntableStatus> SupervisedTurntable::ReadStatus() { return controller_->ReadStatus(); }
Status SupervisedTurntable::Enable() { return motion_.Enable(); }
Status SupervisedTurntable::Disable() { return motion_.Disable(); }
Status SupervisedTurntable::Stop() { return motion_.Stop(); }
Status SupervisedTurntable::ResetFault() { return motion_.ResetFault(); }
Status SupervisedTurntable::Home() { return motion_.Home(); }
Result<MoveReport> SupervisedTurntable::MoveTo(AnglePair target) { return motion_.MoveTo(target); }

}  // namespace standcal::drivers
