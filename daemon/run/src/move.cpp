#include "move.hpp"

#include <optional>

namespace standcal::run {

namespace {

// A link problem or a busy controller: passing; the move is tried again.
bool LinkError(Error::Code c) { return IsLinkError(c) || c == Error::Code::kBusy; }

Error Fatal(const Error& e) { return MakeError(Error::Code::kDeviceFault, e.message); }

}  // namespace

Result<drivers::MoveReport> MoveWithRecovery(RunSession& s, drivers::AnglePair target) {
  drivers::Turntable& tt = s.turntable();
  WallClock& clock = s.clock();
  const WallTime t0 = clock.Now();
  const WallSeconds recovery(s.config.run.io_recovery_s);
  int fault_resets = 0, enables = 0;
  WallSeconds delay(0.2);
  // A link problem: back off and try again, for up to run.io_recovery_s.
  // Only a lost link leaves the run to be continued; a controller that
  // stayed busy that long fails this attempt with its own text.
  auto retry_link = [&](const Error& e) -> std::optional<Error> {
    if (clock.Since(t0) + delay > recovery) {
      if (e.code == Error::Code::kBusy)
        return MakeError(Error::Code::kBusy, "the turntable controller stayed busy for more than run.io_recovery_s (" +
                                                 std::to_string(int(recovery.count())) + " s): " + e.message);
      return MakeError(Error::Code::kNotConnected, "the turntable link was lost for more than run.io_recovery_s (" +
                                                       std::to_string(int(recovery.count())) + " s): " + e.message);
    }
    s.Warn("move failed (" + e.message + "); retrying in " + std::to_string(int(delay.count() * 1000)) + " ms (" +
           std::to_string(int(clock.Since(t0).count())) + " of run.io_recovery_s " +
           std::to_string(int(recovery.count())) + " s)");
    if (!s.Backoff(delay)) return MakeError(Error::Code::kCancelled, "stopped while the turntable link was down");
    delay = Min(delay * 2, WallSeconds(3.0));
    return std::nullopt;
  };
  for (;;) {
    auto move = tt.MoveTo(target);
    if (move.ok()) return move;
    if (s.StopWanted() || move.error().code == Error::Code::kCancelled)
      return MakeError(Error::Code::kCancelled, move.error().message);
    const Error::Code code = move.error().code;
    if (code == Error::Code::kMissedTarget) return move;  // the driver re-commanded already: a real miss
    // The controller's own refusal fails this attempt with its text; a
    // reply the description does not allow, or a fatal error, ends the run.
    if (code == Error::Code::kRefused || code == Error::Code::kProtocol || code == Error::Code::kFatal) return move;
    if (LinkError(code)) {
      if (auto e = retry_link(move.error())) return *e;
      continue;  // the driver reconnects on the next request
    }
    if (code != Error::Code::kDeviceFault) return Fatal(move.error());
    // The controller refused or stopped the move: what does it say now?
    auto st = tt.ReadStatus();
    if (!st.ok()) {
      if (!LinkError(st.error().code)) return Fatal(st.error());
      if (auto e = retry_link(st.error())) return *e;
      continue;
    }
    if (st->estop) {
      // Someone pressed the emergency stop: software never releases it.
      return MakeError(Error::Code::kDeviceFault,
                       "emergency stop is active (" + move.error().message +
                           "); the run is stopped. Release the e-stop, check the stand, then start a new run; "
                           "every position measured so far is kept in the store");
    }
    Status recovered = OkStatus();
    if (st->fault || st->limit) {
      if (++fault_resets > 2)
        return Fatal(MakeError(code, move.error().message + " (the fault came back after 2 resets)"));
      s.Warn("move failed (" + move.error().message + "); resetting the fault");
      recovered = tt.ResetFault();
      if (recovered.ok()) recovered = tt.Enable();
    } else if (!st->enabled) {
      // No fault, just not enabled: the controller restarted (power, watchdog).
      if (++enables > 2) return Fatal(move.error());
      s.Warn("move failed (" + move.error().message +
             "): the axes are not enabled (the controller restarted?); enabling them");
      recovered = tt.Enable();
    } else if (++fault_resets > 2) {
      return Fatal(move.error());  // refused for a reason the status does not show
    }
    if (!recovered.ok()) {
      if (!LinkError(recovered.error().code)) return Fatal(recovered.error());
      if (auto e = retry_link(recovered.error())) return *e;
    }
  }
}

Status StopAxes(RunSession& s) {
  Status last = OkStatus();
  WallSeconds delay(0.1);
  WallClock& clock = s.clock();
  const WallTime t0 = clock.Now();
  for (int i = 0; i < 6 && (i == 0 || clock.Since(t0) < WallSeconds(8)); ++i) {  // each try may reconnect (seconds)
    last = s.turntable().Stop();
    if (last.ok()) return last;
    clock.SleepFor(delay);
    delay = delay * 2;
    s.Heartbeat();
  }
  return last;
}

}  // namespace standcal::run
