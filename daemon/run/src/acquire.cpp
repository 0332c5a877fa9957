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
  // The dwell is `need` sample slots by the block's counter: samples lost in
  // it (docs/daemon.md §1, "Lost samples") shorten it by their number, not
  // lengthen it in time.
  const size_t need = size_t(std::ceil(duration.count() * rate));
  const size_t angle_every = std::max<size_t>(1, size_t(std::llround(r.angle_read_interval_s * rate)));
  const WallSeconds wall = time.ToWall(duration);
  const WallSeconds recovery(r.io_recovery_s);
  // Encoder reads: one each time the samples reach another read interval
  // (`angle_every` slots), and one more asked after the last slot arrived, so
  // that readings bracket the samples. Reads a slow turntable made late are
  // not made up for afterwards (the coverage check judges the gaps they
  // left): a dwell takes its stand time, not one reply time per interval.
  bool read_after_end = false;
  auto angles_done = [&] { return !with_angles || read_after_end; };

  std::vector<drivers::BlockSample> samples, batch;
  std::vector<double> arrival_wall;                           // per sample, wall s since t0
  std::vector<std::pair<double, drivers::AnglePair>> angles;  // (wall s since t0, angles)
  std::vector<std::pair<double, double>> host_pauses;         // the loop's own pauses, wall s since t0
  WallTime t0{}, last_sample{}, last_iteration{};
  WallSeconds host_stall(0), slowest_read(0);
  size_t covered = 0;  // slots from the first sample to the last kept (counter difference + 1)
  drivers::LossesBefore trailing;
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
    read_after_end = false;
    host_pauses.clear();
    covered = 0;
    trailing = {};
    next_angle_at = 0;
    t0 = last_sample = last_iteration = next_angle_try = clock.Now();
    host_stall = slowest_read = WallSeconds(0);
  };
  // Keeps a sample of the dwell: its arrival is its own stamp (the reader
  // thread's, BlockSample::time) on the run's clock — `now` less how long it
  // waited in the host's buffer since.
  auto keep = [&](drivers::BlockSample& x, WallTime now, std::chrono::steady_clock::time_point host_now) {
    if (covered >= need) return;
    if (samples.empty()) {
      covered = 1;
    } else {
      const uint32_t step = x.counter - samples.back().counter;
      if (step == 0 || step > 0x80000000u) {
        covered = need;  // the counter went back: kept for the check to name, and the dwell ends
      } else if (covered + step > need) {
        trailing = x.losses;  // past the dwell: what it says was lost is the dwell's tail
        covered = need;
        return;
      } else {
        covered += step;
      }
    }
    const double waited = std::chrono::duration<double>(host_now - x.time).count();
    arrival_wall.push_back(Between(t0, now).count() - std::max(0.0, waited));
    samples.push_back(std::move(x));
  };
  start();
  while (covered < need || !angles_done()) {
    if (s.StopWanted()) return MakeError(Error::Code::kCancelled, "stopped while measuring");
    const WallTime iteration = clock.Now();
    const WallSeconds paused = Between(last_iteration, iteration);
    host_stall = Max(host_stall, paused);
    if (paused > kHostJitter)
      host_pauses.push_back({Between(t0, last_iteration).count(), Between(t0, iteration).count()});
    last_iteration = iteration;
    if (covered < need) {
      batch.clear();
      if (auto polled = block.Poll(batch, std::chrono::milliseconds(5)); !polled.ok()) {
        if (auto reopened = ReopenBlock(s, polled.error()); !reopened.ok()) return reopened.error();
        if (++reopen_attempts > 10)
          return MakeError(Error::Code::kIo, "block stream keeps failing after reopening: " + polled.error().message);
        start();  // a gap in the dwell: start it again
        continue;
      }
      if (!batch.empty()) {
        const WallTime now = clock.Now();
        const auto host_now = std::chrono::steady_clock::now();
        for (auto& x : batch) keep(x, now, host_now);
        last_sample = now;
      }
    }
    const WallTime now = clock.Now();
    if (covered < need && Between(last_sample, now) > Max(WallSeconds(2.0), time.ToWall(StandSeconds(50.0 / rate))))
      return MakeError(Error::Code::kTimeout, "block stream: no sample for " +
                                                  std::to_string(time.ToStand(Between(last_sample, now)).count()) +
                                                  " s: the block stopped sending (or its line is broken)");
    // An encoder read when one is due, stamped with the host time of the
    // read (converted to stand time after the dwell); at most one between two
    // polls of the block. A failing read is retried with back-off while the
    // samples keep coming.
    if (!samples.empty() && (next_angle_at < covered || covered >= need) && !angles_done() &&
        clock.Now() >= next_angle_try) {
      const bool at_end = covered >= need;
      const WallTime asked = clock.Now();
      auto reading = s.turntable().ReadAngles();
      slowest_read = Max(slowest_read, clock.Since(asked));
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
      } else {
        if (encoders_lost_since) s.Log(store::EventLevel::kInfo, "encoders readable again");
        encoders_lost_since.reset();
        angle_delay = angle_delay_min;
        angles.push_back({(Between(t0, asked) + clock.Since(asked) / 2).count(), reading->angles});
        next_angle_at = (covered / angle_every + 1) * angle_every;  // the next interval the samples reach
        read_after_end = at_end;
      }
    }
    if (clock.Since(t0) > wall * 3 + WallSeconds(10))
      return MakeError(Error::Code::kTimeout, std::string(with_angles ? "acquisition" : "block settling") +
                                                  " took more than 3× its stand time in wall time");
    // All samples in, an encoder read waiting for its back-off: wait for it.
    if (covered >= need && clock.Now() < next_angle_try)
      clock.SleepFor(Min(Between(clock.Now(), next_angle_try), WallSeconds(0.02)));
    s.Heartbeat();
  }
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
    a.timing.losses.push_back(x.losses);
    min_latency = std::min(min_latency, arrival - counter_time);
  }
  if (!std::isfinite(min_latency)) min_latency = 0;
  for (const auto& [host_s, angle] : angles) {
    a.series.angle_t_s.push_back(time.ToStand(WallSeconds(host_s)).count() - min_latency);
    a.series.alpha_deg.push_back(angle.alpha_deg);
    a.series.beta_deg.push_back(angle.beta_deg);
  }
  // The longest time between two samples that the loop's own pauses do not
  // explain (a synchronous block is read only when the loop runs); judged
  // only for a format without a counter.
  double silence = 0;
  for (size_t k = 1; k < arrival_wall.size(); ++k) {
    const double from = arrival_wall[k - 1], to = arrival_wall[k];
    if (to - from <= silence) continue;
    bool paused = false;
    for (const auto& [p0, p1] : host_pauses) paused = paused || (p0 < to && p1 > from);
    if (!paused) silence = to - from;
  }
  a.timing.has_counter = s.config.block.format.HasCounter();
  a.timing.slots = need;
  a.timing.trailing_losses = trailing;
  a.timing.sample_rate_hz = rate;
  a.timing.longest_silence_s = time.ToStand(WallSeconds(silence)).count();
  a.timing.longest_host_stall_s = time.ToStand(host_stall).count();
  a.timing.host_allowance_s = time.ToStand(kHostJitter).count();
  a.timing.encoder_error = encoder_error;
  a.timing.longest_encoder_read_s = time.ToStand(slowest_read).count();
  return a;
}

}  // namespace standcal::run
