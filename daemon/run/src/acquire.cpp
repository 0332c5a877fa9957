// The samples are timed by the block's own counter (stand time), so their
// statistics depend neither on how the host scheduled this process nor on the
// simulator's time scale.
//
// An encoder reading happens *now*, while the samples may have waited in the
// serial buffers: when the host falls behind the stream, readings are later
// than the samples they sit beside. So each reading is stamped with the host
// time of the read, in stand time, minus the smallest latency seen in this
// dwell (host arrival − counter time of each sample): a reading taken while
// the freshest samples were arriving gets its counter time, a late one a
// later time. check_dwell then verifies that the readings cover the samples
// used, and that the stream itself was whole (dwell_checks.hpp).
#include "acquire.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace standcal::run {

namespace {

constexpr WallSeconds kHostJitter(0.05);  // host scheduling the checks tolerate (× the time scale)

// Worth retrying: the link, a busy controller (a protocol error or a refusal is not).
bool LinkError(Error::Code c) { return IsLinkError(c) || c == Error::Code::kBusy; }

// The block's port failed (unplugged, hung up): reopen it with back-off for
// up to run.io_recovery_s.
Status ReopenBlock(RunSession& s, const Error& lost) {
  s.Warn("block stream error (" + lost.message + "); reopening");
  s.block().Close();
  WallClock& clock = s.clock();
  const WallTime lost_at = clock.Now();
  const WallSeconds recovery(s.config.run.io_recovery_s);
  WallSeconds delay(0.05);
  while (true) {
    Status reopened = s.block().Open();
    if (reopened.ok()) break;
    if (clock.Since(lost_at) + delay > recovery)
      return MakeError(Error::Code::kNotConnected, "block stream lost: " + lost.message + "; reopening for " +
                                                       std::to_string(int(recovery.count())) +
                                                       " s (run.io_recovery_s) failed: " + reopened.error().message);
    s.PublishDevices();
    if (!s.Backoff(delay)) return MakeError(Error::Code::kCancelled, "stopped while the block was disconnected");
    delay = Min(delay * 2, WallSeconds(2.0));
  }
  s.Log(store::EventLevel::kInfo, "block reopened after " + std::to_string(clock.Since(lost_at).count()) + " s");
  return OkStatus();
}

}  // namespace

Result<Acquisition> Acquire(RunSession& s, StandSeconds duration, bool with_angles) {
  const settings::RunOptions& r = s.config.run;
  const double rate = s.config.block.sample_rate_hz;
  const TimeBase time = s.time();
  WallClock& clock = s.clock();
  drivers::AccelerometerBlock& block = s.block();
  const size_t need = size_t(std::ceil(duration.count() * rate));
  const size_t angle_every = std::max<size_t>(1, size_t(std::llround(r.angle_read_interval_s * rate)));
  const WallSeconds wall = time.ToWall(duration);
  const WallSeconds recovery(r.io_recovery_s);
  // Without encoder reads the angle condition below is met from the start.
  auto angles_done = [&](size_t n) { return !with_angles || n * angle_every >= need; };

  std::vector<drivers::BlockSample> samples;
  std::vector<double> arrival_wall;                           // per sample, wall s since t0
  std::vector<std::pair<double, drivers::AnglePair>> angles;  // (wall s since t0, angles)
  WallTime t0{}, last_sample{}, last_iteration{};
  WallSeconds silence(0), host_stall(0);
  bool host_paused_while_waiting = false;
  size_t next_angle_at = 0;
  int reopen_attempts = 0;
  WallTime next_angle_try{};
  // Encoder reads that fail are retried from 20 ms, doubling up to one read
  // interval: a short glitch costs a few readings, not the coverage.
  const WallSeconds angle_delay_min(0.02);
  const WallSeconds angle_delay_max =
      Min(WallSeconds(1.0), Max(angle_delay_min, time.ToWall(StandSeconds(r.angle_read_interval_s))));
  WallSeconds angle_delay = angle_delay_min;
  std::optional<WallTime> encoders_lost_since;
  std::string encoder_error;
  auto start = [&] {
    block.Flush();
    samples.clear();
    arrival_wall.clear();
    angles.clear();
    next_angle_at = 0;
    t0 = last_sample = last_iteration = next_angle_try = clock.Now();
    silence = host_stall = WallSeconds(0);
    host_paused_while_waiting = false;
  };
  start();
  while (samples.size() < need || !angles_done(angles.size())) {
    if (s.StopWanted()) return MakeError(Error::Code::kCancelled, "stopped while measuring");
    const WallTime iteration = clock.Now();
    const WallSeconds paused = Between(last_iteration, iteration);
    host_stall = Max(host_stall, paused);
    if (paused > kHostJitter) host_paused_while_waiting = true;
    last_iteration = iteration;
    const size_t before = samples.size();
    if (samples.size() < need) {
      if (auto polled = block.Poll(samples, std::chrono::milliseconds(5)); !polled.ok()) {
        if (auto reopened = ReopenBlock(s, polled.error()); !reopened.ok()) return reopened.error();
        if (++reopen_attempts > 10)
          return MakeError(Error::Code::kIo, "block stream keeps failing after reopening: " + polled.error().message);
        start();  // a gap in the dwell: start it again
        continue;
      }
    }
    const WallTime now = clock.Now();
    if (samples.size() > before) {
      if (!host_paused_while_waiting) silence = Max(silence, Between(last_sample, now));
      host_paused_while_waiting = false;
      last_sample = now;
      arrival_wall.resize(samples.size(), Between(t0, now).count());
    }
    if (samples.size() < need &&
        Between(last_sample, now) > Max(WallSeconds(2.0), time.ToWall(StandSeconds(50.0 / rate))))
      return MakeError(Error::Code::kTimeout, "block stream: no sample for " +
                                                  std::to_string(time.ToStand(Between(last_sample, now)).count()) +
                                                  " s: the block stopped sending (or its line is broken)");
    // One encoder read per `angle_every` samples received, stamped with the
    // host time of the read (converted to stand time after the dwell). A
    // failing read is retried with back-off while the samples keep coming.
    while (!samples.empty() && next_angle_at < samples.size() && !angles_done(angles.size()) &&
           clock.Now() >= next_angle_try) {
      const WallTime asked = clock.Now();
      auto reading = s.turntable().ReadAngles();
      if (!reading.ok()) {
        if (!LinkError(reading.error().code)) {
          // A reply the description does not allow, or a fatal error, ends the run (position_measurer.hpp).
          const Error::Code code = reading.error().code;
          const bool ends = code == Error::Code::kProtocol || code == Error::Code::kFatal;
          return MakeError(ends ? code : Error::Code::kIo, "encoders unreadable: " + reading.error().message);
        }
        encoder_error = reading.error().message;
        if (!encoders_lost_since) {
          encoders_lost_since = asked;
          s.Warn("encoder read failed during the dwell (" + encoder_error + "); retrying with back-off");
        } else if (clock.Since(*encoders_lost_since) > recovery) {
          // Only a lost link leaves the run to be continued; a controller
          // that stayed busy fails this attempt.
          const bool busy = reading.error().code == Error::Code::kBusy;
          return MakeError(busy ? Error::Code::kBusy : Error::Code::kNotConnected,
                           std::string(busy ? "the turntable controller stayed busy" : "the turntable link was lost") +
                               " for more than run.io_recovery_s (" + std::to_string(int(recovery.count())) +
                               " s) during the dwell: " + encoder_error);
        }
        next_angle_try = clock.Now() + angle_delay;
        angle_delay = Min(angle_delay * 2, angle_delay_max);
        break;
      }
      if (encoders_lost_since) s.Log(store::EventLevel::kInfo, "encoders readable again");
      encoders_lost_since.reset();
      angle_delay = angle_delay_min;
      angles.push_back({(Between(t0, asked) + clock.Since(asked) / 2).count(), reading->angles});
      next_angle_at += angle_every;
    }
    if (clock.Since(t0) > wall * 3 + WallSeconds(10))
      return MakeError(Error::Code::kTimeout, std::string(with_angles ? "acquisition" : "block settling") +
                                                  " took more than 3× its stand time in wall time");
    // All samples in, an encoder read waiting for its back-off: wait for it.
    if (samples.size() >= need && clock.Now() < next_angle_try)
      clock.SleepFor(Min(Between(clock.Now(), next_angle_try), WallSeconds(0.02)));
    s.Heartbeat();
  }
  samples.resize(need);
  arrival_wall.resize(need);
  Acquisition a;
  const uint32_t c0 = samples.front().counter;
  double min_latency = std::numeric_limits<double>::infinity();  // (arrival − counter time), stand s
  for (size_t k = 0; k < samples.size(); ++k) {
    const drivers::BlockSample& x = samples[k];
    const double counter_time = double(uint32_t(x.counter - c0)) / rate;
    const double arrival = time.ToStand(WallSeconds(arrival_wall[k])).count();
    a.series.accel_t_s.push_back(counter_time);
    for (int i = 0; i < 3; ++i) a.series.accel[i].push_back(x.reading[i]);
    a.series.temperature_c.push_back(x.temperature_c);
    a.timing.counters.push_back(x.counter);
    a.timing.arrival_s.push_back(arrival);
    min_latency = std::min(min_latency, arrival - counter_time);
  }
  if (!std::isfinite(min_latency)) min_latency = 0;
  for (const auto& [host_s, angle] : angles) {
    a.series.angle_t_s.push_back(time.ToStand(WallSeconds(host_s)).count() - min_latency);
    a.series.alpha_deg.push_back(angle.alpha_deg);
    a.series.beta_deg.push_back(angle.beta_deg);
  }
  a.timing.sample_rate_hz = rate;
  a.timing.longest_silence_s = time.ToStand(silence).count();
  a.timing.longest_host_stall_s = time.ToStand(host_stall).count();
  a.timing.host_allowance_s = time.ToStand(kHostJitter).count();
  a.timing.encoder_error = encoder_error;
  return a;
}

}  // namespace standcal::run
