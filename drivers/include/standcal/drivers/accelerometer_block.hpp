#pragma once
// The accelerometer block's sample stream, as the daemon sees it.
#include <array>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "standcal/common/result.hpp"

namespace standcal::drivers {

// What the stream lost between the previous sample delivered and this one:
// the reasons behind a gap in the counter before it (docs/protocols.md §3,
// "Losses"). A gap with none of these is a counter gap proper: the block did
// not send those samples, or whole frames were lost on the line or in the
// port's buffer without a trace.
struct LossesBefore {
  uint32_t bad_frames = 0;     // frames that failed the integrity check (checksum, impossible length)
  uint32_t invalid = 0;        // intact frames the block's status flagged invalid (dropped)
  uint32_t overflowed = 0;     // samples the host's buffer dropped (its consumer fell behind)
  uint32_t garbage_bytes = 0;  // bytes in no intact frame (a frame whose sync word was hit is lost this way)
  bool Any() const { return bad_frames || invalid || overflowed || garbage_bytes; }
  void Add(const LossesBefore& o) {
    bad_frames += o.bad_frames;
    invalid += o.invalid;
    overflowed += o.overflowed;
    garbage_bytes += o.garbage_bytes;
  }
};

struct BlockSample {
  uint32_t counter = 0;
  std::array<double, 3> reading{};             // in the configured unit (block.unit), scaled
  double temperature_c = 0;                    // NaN when the block's format has no temperature field
  std::chrono::steady_clock::time_point time;  // when its bytes arrived at the host (the read that returned them)
  LossesBefore losses;                         // what was lost just before it
};

struct StreamStats {
  uint64_t frames_ok = 0;
  uint64_t frames_bad_crc = 0;  // failed the integrity check (checksum, impossible length)
  uint64_t garbage_bytes = 0;
  uint64_t samples_missing = 0;  // gaps in the counter (or, without one, from arrival timing)
  uint64_t counter_gaps = 0;     // how many gaps those samples_missing fell in
  uint64_t samples_invalid = 0;  // intact frames flagged invalid by their status bits: dropped
  // Samples the host's own buffer dropped because they were not read in time
  // (a reader per device, BlockReader): counted when the gap they leave is
  // delivered, so samples nobody wanted (between dwells) are not counted.
  uint64_t samples_overflowed = 0;
  uint64_t reconnects = 0;
  uint64_t io_errors = 0;
  std::string last_error;
};

class AccelerometerBlock {
 public:
  virtual ~AccelerometerBlock() = default;
  virtual Status Open() = 0;
  virtual void Close() = 0;
  // Appends the complete, intact samples that arrived since the last call to
  // `out`; waits at most `timeout` for the first one. A closed/vanished port
  // is an error value (the caller may Close() and Open() again).
  virtual Status Poll(std::vector<BlockSample>& out, std::chrono::milliseconds timeout) = 0;
  // Discards what arrived so far (e.g. before a dwell starts): the next Poll
  // returns only samples that arrive after this call. Not a loss.
  virtual void Flush() = 0;
  virtual StreamStats Stats() const = 0;
  virtual std::string Describe() const = 0;  // e.g. "serial /dev/pts/3 115200 8N1"
};

}  // namespace standcal::drivers
