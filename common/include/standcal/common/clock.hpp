#pragma once
// Time in the run loop: two kinds of seconds that must never share a double.
//
//  * Wall seconds: the host's clock — what sleeps, time-outs, back-off and
//    `run.io_recovery_s` count.
//  * Stand seconds: the stand's and the block's own time — what every other
//    `run.*` time, the block's sample counter and the simulator count. On
//    real hardware the two advance together; the simulator runs
//    `time_scale` stand seconds per wall second (docs/simulator.md).
//
// A WallClock tells the time and sleeps. The steady clock does so for real;
// VirtualWallClock (virtual_clock.hpp) only advances when slept on, so the
// in-process fake stand runs a whole calibration in milliseconds.
#include <algorithm>
#include <chrono>
#include <functional>
#include <thread>

namespace standcal {

template <typename Tag>
class Seconds {
 public:
  constexpr Seconds() = default;
  constexpr explicit Seconds(double s) : s_(s) {}
  constexpr double count() const { return s_; }
  constexpr Seconds operator+(Seconds o) const { return Seconds(s_ + o.s_); }
  constexpr Seconds operator-(Seconds o) const { return Seconds(s_ - o.s_); }
  constexpr Seconds operator*(double k) const { return Seconds(s_ * k); }
  constexpr Seconds operator/(double k) const { return Seconds(s_ / k); }
  constexpr double operator/(Seconds o) const { return s_ / o.s_; }
  Seconds& operator+=(Seconds o) {
    s_ += o.s_;
    return *this;
  }
  constexpr auto operator<=>(const Seconds&) const = default;

 private:
  double s_ = 0;
};
struct WallTag {};
struct StandTag {};
using WallSeconds = Seconds<WallTag>;
using StandSeconds = Seconds<StandTag>;

template <typename Tag>
constexpr Seconds<Tag> Max(Seconds<Tag> a, Seconds<Tag> b) {
  return a < b ? b : a;
}
template <typename Tag>
constexpr Seconds<Tag> Min(Seconds<Tag> a, Seconds<Tag> b) {
  return a < b ? a : b;
}

// A moment of a WallClock (steady_clock's time point; a virtual clock starts at its epoch).
using WallTime = std::chrono::steady_clock::time_point;
inline WallSeconds Between(WallTime from, WallTime to) {
  return WallSeconds(std::chrono::duration<double>(to - from).count());
}
inline WallTime operator+(WallTime t, WallSeconds d) {
  return t + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(d.count()));
}

// How stand time relates to wall time: stand seconds per wall second (the
// simulator's time_scale; 1 for real hardware and the in-process fake).
class TimeBase {
 public:
  constexpr TimeBase() = default;
  constexpr explicit TimeBase(double stand_per_wall) : scale_(stand_per_wall) {}
  constexpr double stand_per_wall() const { return scale_; }
  constexpr StandSeconds ToStand(WallSeconds w) const { return StandSeconds(w.count() * scale_); }
  constexpr WallSeconds ToWall(StandSeconds s) const { return WallSeconds(s.count() / scale_); }

 private:
  double scale_ = 1.0;
};

class WallClock {
 public:
  virtual ~WallClock() = default;
  virtual WallTime Now() const = 0;
  virtual void SleepFor(WallSeconds d) = 0;
  WallSeconds Since(WallTime t) const { return Between(t, Now()); }
};

// The host's steady clock; sleeps for real.
class SteadyWallClock final : public WallClock {
 public:
  WallTime Now() const override { return std::chrono::steady_clock::now(); }
  void SleepFor(WallSeconds d) override {
    if (d.count() > 0) std::this_thread::sleep_for(std::chrono::duration<double>(d.count()));
  }
};

// Sleeps `d` on `clock` in slices of at most `slice`, returning false as soon
// as `stop()` is true (checked before each slice), true when the time passed.
// Long waits stay interruptible by an abort or a signal.
inline bool SleepUnless(WallClock& clock, WallSeconds d, const std::function<bool()>& stop,
                        WallSeconds slice = WallSeconds(0.02)) {
  const WallTime until = clock.Now() + d;
  while (clock.Now() < until) {
    if (stop && stop()) return false;
    clock.SleepFor(Min(slice, Between(clock.Now(), until)));
  }
  return !(stop && stop());
}

}  // namespace standcal
