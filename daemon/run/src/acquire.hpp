#pragma once
// Acquire: block samples (and, for a dwell, encoder readings) for a stretch
// of stand time (docs/daemon.md §6.3).
#include "run_session.hpp"
#include "standcal/checks/dwell_checks.hpp"

namespace standcal::run {

struct Acquisition {
  checks::PositionSeries series;  // samples timed by their counter; encoder readings in the same stand seconds
  checks::DwellTiming timing;     // how the samples arrived, for the stream checks
};

// `duration × block.sample_rate_hz` samples by the block's counter; with
// `with_angles` the encoders every run.angle_read_interval_s of sample time.
// The error codes: kCancelled (abort, signal), kNotConnected (the block's
// port, or the turntable's link for the encoder reads, stayed lost longer
// than run.io_recovery_s: the run stops, to be continued); any other code
// fails this attempt (the stream went silent, kept failing, took too long,
// the encoders answered with something other than a link error).
Result<Acquisition> Acquire(RunSession& session, StandSeconds duration, bool with_angles);

}  // namespace standcal::run
