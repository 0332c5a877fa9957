#pragma once
// A wall clock that only advances when someone sleeps on it: the time base of
// the in-process fake stand (hardware.backend: fake) and of the run loop's
// policy tests. Deterministic, and a run that would take an hour of bench
// time takes as long as the host needs to compute it. One thread only.
#include <functional>
#include <utility>
#include <vector>

#include "standcal/common/clock.hpp"

namespace standcal {

class VirtualWallClock final : public WallClock {
 public:
  WallTime Now() const override { return now_; }
  void SleepFor(WallSeconds d) override { Advance(d); }

  // Moves the clock forward (never back) and then calls the hooks with the
  // new time. A hook may advance the clock again (a host stall, a test's
  // script); hooks are not re-entered meanwhile.
  void Advance(WallSeconds d) {
    if (d.count() > 0) now_ = now_ + d;
    if (in_hook_) return;
    in_hook_ = true;
    for (size_t i = 0; i < hooks_.size(); ++i) hooks_[i](now_);
    in_hook_ = false;
  }
  // Called after every advance (tests inject operator commands, host stalls…).
  void OnAdvance(std::function<void(WallTime)> hook) { hooks_.push_back(std::move(hook)); }
  // Seconds since the clock was created.
  WallSeconds Elapsed() const { return Between(WallTime{}, now_); }

 private:
  WallTime now_{};
  bool in_hook_ = false;
  std::vector<std::function<void(WallTime)>> hooks_;
};

}  // namespace standcal
