#include "standcal/sim/in_process_rig.hpp"

#include <algorithm>
#include <cstring>
#include <string>

namespace standcal::sim {

InProcessRig::InProcessRig(const SimOptions& options, std::shared_ptr<WallClock> clock, double time_scale)
    : rig_(options), clock_(std::move(clock)), scale_(time_scale), start_(clock_->Now()) {
  rig_.SetOwnerFaultHandler([this](const OwnerFault& f) { OnOwnerFault(f); });
  rig_.ApplyStartFaults();
}

void InProcessRig::OnOwnerFault(const OwnerFault& f) {
  const WallTime now = clock_->Now();
  const WallSeconds ms(f.value / 1000.0);
  if (f.reg == reg::kDisconnectMs || f.reg == -3) {
    link_down_until_ = f.value ? now + ms : WallTime{};
  } else if (f.reg == -1) {
    line_gone_until_ = std::max(line_gone_until_, now + ms);
    if (line_open_) line_hung_up_ = true;
  }
}

void InProcessRig::CatchUp() {
  const double t = Between(start_, clock_->Now()).count() * scale_;
  step_bytes_.clear();
  rig_.AdvanceTo(t, step_bytes_);
  if (!line_open_ || line_hung_up_ || clock_->Now() < line_gone_until_) return;  // nobody can receive them
  if (line_read_ > 0 && line_read_ == line_.size()) {
    line_.clear();
    line_read_ = 0;
  }
  const size_t room = kLineBufferBytes - std::min(kLineBufferBytes, LineAvailable());
  const size_t take = std::min(room, step_bytes_.size());
  line_.insert(line_.end(), step_bytes_.begin(), step_bytes_.begin() + long(take));
  line_bytes_lost_ += step_bytes_.size() - take;
}

Status InProcessRig::Exchange(WallSeconds response_timeout, const char* what) {
  CatchUp();
  auto& knobs = rig_.knobs();
  const auto fail = [&](Error::Code code, const std::string& why) {
    return MakeError(code, std::string("in-process stand: ") + what + ": " + why);
  };
  if (clock_->Now() < link_down_until_) {
    clock_->SleepFor(WallSeconds(kRequestLatencyS));
    return fail(Error::Code::kNotConnected, "cannot connect: Connection refused");
  }
  if (knobs[reg::kDropRequests] > 0) {
    --knobs[reg::kDropRequests];
    clock_->SleepFor(response_timeout);
    return fail(Error::Code::kTimeout, "no reply within " + std::to_string(response_timeout.count()) + " s");
  }
  const WallSeconds delay(knobs[reg::kResponseDelayMs] / 1000.0 + kRequestLatencyS);
  if (delay > response_timeout) {
    clock_->SleepFor(response_timeout);
    return fail(Error::Code::kTimeout, "no reply within " + std::to_string(response_timeout.count()) + " s");
  }
  clock_->SleepFor(delay);
  CatchUp();
  if (knobs[reg::kExceptionReplies] > 0) {
    --knobs[reg::kExceptionReplies];
    return fail(Error::Code::kBusy, "exception reply: Slave device or server failure");  // Modbus 0x04: ask again
  }
  if (knobs[reg::kCorruptCrc] > 0) {
    --knobs[reg::kCorruptCrc];
    return fail(Error::Code::kIo, "reply with a bad CRC");
  }
  return OkStatus();
}

Status InProcessRig::OpenLine() {
  CatchUp();
  if (clock_->Now() < line_gone_until_)
    return MakeError(Error::Code::kNotConnected, "in-process block line: the port is gone (No such file or directory)");
  line_open_ = true;
  line_hung_up_ = false;
  line_.clear();
  line_read_ = 0;
  return OkStatus();
}

void InProcessRig::CloseLine() {
  line_open_ = false;
  line_hung_up_ = false;
  line_.clear();
  line_read_ = 0;
}

bool InProcessRig::LineHungUp() {
  if (!line_hung_up_) return false;
  CloseLine();
  return true;
}

size_t InProcessRig::ReadLine(uint8_t* buf, size_t size) {
  const size_t n = std::min(size, LineAvailable());
  if (n == 0) return 0;  // an empty line buffer has no data() to copy from (memcpy of null is undefined)
  std::memcpy(buf, line_.data() + line_read_, n);
  line_read_ += n;
  return n;
}

void InProcessRig::DiscardLine() {
  CatchUp();
  line_.clear();
  line_read_ = 0;
}

}  // namespace standcal::sim
