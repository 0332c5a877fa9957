#include "standcal/sim/in_process_rig.hpp"

#include <algorithm>
#include <cstring>
#include <string>

namespace standcal::sim {

InProcessRig::InProcessRig(const SimOptions& options, std::shared_ptr<WallClock> clock, double time_scale)
    : rig_(options),
      clock_(std::move(clock)),
      scale_(time_scale),
      start_(clock_->Now()),
      lines_(rig_.BlockCount()),
      step_bytes_(rig_.BlockCount()) {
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
    for (Line& line : lines_)
      if (line.open) line.hung_up = true;
  }
}

void InProcessRig::CatchUp() {
  const double t = Between(start_, clock_->Now()).count() * scale_;
  for (auto& bytes : step_bytes_) bytes.clear();
  rig_.AdvanceTo(t, step_bytes_);
  const bool gone = clock_->Now() < line_gone_until_;
  for (size_t i = 0; i < lines_.size(); ++i) {
    Line& line = lines_[i];
    const std::vector<uint8_t>& got = step_bytes_[i];
    if (!line.open || line.hung_up || gone) continue;  // nobody can receive them
    if (line.read > 0 && line.read == line.bytes.size()) {
      line.bytes.clear();
      line.read = 0;
    }
    const size_t room = kLineBufferBytes - std::min(kLineBufferBytes, line.Available());
    const size_t take = std::min(room, got.size());
    line.bytes.insert(line.bytes.end(), got.begin(), got.begin() + long(take));
    line.bytes_lost += got.size() - take;
  }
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

Status InProcessRig::OpenLine(size_t block) {
  Line& line = lines_.at(block);
  CatchUp();
  if (clock_->Now() < line_gone_until_)
    return MakeError(Error::Code::kNotConnected, "in-process block line: the port is gone (No such file or directory)");
  line.open = true;
  line.hung_up = false;
  line.bytes.clear();
  line.read = 0;
  return OkStatus();
}

void InProcessRig::CloseLine(size_t block) {
  Line& line = lines_.at(block);
  line.open = false;
  line.hung_up = false;
  line.bytes.clear();
  line.read = 0;
}

bool InProcessRig::LineHungUp(size_t block) {
  if (!lines_.at(block).hung_up) return false;
  CloseLine(block);
  return true;
}

size_t InProcessRig::ReadLine(uint8_t* buf, size_t size, size_t block) {
  Line& line = lines_.at(block);
  const size_t n = std::min(size, line.Available());
  if (n == 0) return 0;  // an empty line buffer has no data() to copy from (memcpy of null is undefined)
  std::memcpy(buf, line.bytes.data() + line.read, n);
  line.read += n;
  return n;
}

void InProcessRig::DiscardLine(size_t block) {
  CatchUp();
  Line& line = lines_.at(block);
  line.bytes.clear();
  line.read = 0;
}

}  // namespace standcal::sim
