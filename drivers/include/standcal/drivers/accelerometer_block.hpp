#pragma once
// The accelerometer block's sample stream, as the daemon sees it.
#include <array>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "standcal/common/result.hpp"

namespace standcal::drivers {

struct BlockSample {
  uint32_t counter = 0;
  std::array<double, 3> reading{};             // in the configured unit (block.unit), scaled
  double temperature_c = 0;                    // NaN when the block's format has no temperature field
  std::chrono::steady_clock::time_point time;  // when the frame was parsed
};

struct StreamStats {
  uint64_t frames_ok = 0;
  uint64_t frames_bad_crc = 0;  // failed the integrity check (checksum, impossible length)
  uint64_t garbage_bytes = 0;
  uint64_t samples_missing = 0;  // gaps in the counter (or, without one, from arrival timing)
  uint64_t samples_invalid = 0;  // intact frames flagged invalid by their status bits: dropped
  uint64_t reconnects = 0;
  uint64_t io_errors = 0;
  std::string last_error;
};

class AccelerometerBlock {
 public:
  virtual ~AccelerometerBlock() = default;
  virtual Status Open() = 0;
  virtual void Close() = 0;
  // Non-blocking: parses whatever bytes have arrived and appends complete,
  // CRC-valid samples to `out`. Waits at most `timeout` for the first byte.
  // A closed/vanished port is an error value (the caller may Open() again).
  virtual Status Poll(std::vector<BlockSample>& out, std::chrono::milliseconds timeout) = 0;
  // Discards buffered bytes and partial frames (e.g. before a dwell starts).
  virtual void Flush() = 0;
  virtual StreamStats Stats() const = 0;
  virtual std::string Describe() const = 0;  // e.g. "serial /dev/pts/3 115200 8N1"
};

}  // namespace standcal::drivers
