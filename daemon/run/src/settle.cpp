#include "settle.hpp"

#include <cmath>

#include "standcal/drivers/register_map.hpp"

namespace standcal::run {

Status Settle(RunSession& s, drivers::AnglePair target) {
  const settings::RunOptions& r = s.config.run;
  WallClock& clock = s.clock();
  const TimeBase time = s.time();
  const StandSeconds settle(r.settle_time_s);
  // Stand time, plus 2 s of wall time for the host's own latency.
  const WallSeconds timeout = time.ToWall(StandSeconds(r.settle_timeout_s)) + WallSeconds(2.0);
  const WallSeconds poll = Min(WallSeconds(0.05), Max(time.ToWall(settle) / 20, WallSeconds(0.001)));
  const double deadband = s.config.turntable.deadband_deg;
  const WallTime t0 = clock.Now();
  bool inside = false;
  WallTime inside_since{};
  std::string read_error;
  while (true) {
    if (s.StopWanted()) return MakeError(Error::Code::kCancelled, "stopped while settling");
    auto reading = s.turntable().ReadAngles();
    const WallTime now = clock.Now();
    if (reading.ok()) {
      const double ea = drivers::AngleErrorDeg(reading->angles.alpha_deg, target.alpha_deg);
      const double eb = drivers::AngleErrorDeg(reading->angles.beta_deg, target.beta_deg);
      if (std::abs(ea) <= deadband && std::abs(eb) <= deadband) {
        if (!inside) {
          inside = true;
          inside_since = now;
        }
        if (time.ToStand(Between(inside_since, now)) >= settle) return OkStatus();
      } else {
        inside = false;
      }
    } else {
      if (read_error.empty()) s.Warn("encoder read failed while settling (" + reading.error().message + "); retrying");
      read_error = reading.error().message;
    }
    if (clock.Since(t0) > timeout)
      return MakeError(Error::Code::kTimeout,
                       "did not settle inside the deadband (" + std::to_string(deadband) + "°) for " +
                           std::to_string(r.settle_time_s) + " s within " + std::to_string(r.settle_timeout_s) + " s" +
                           (read_error.empty() ? "" : " (last encoder read failed: " + read_error + ")"));
    s.Heartbeat();
    clock.SleepFor(poll);
  }
}

}  // namespace standcal::run
