#pragma once
// The original accelerometer block frame (docs/protocols.md §2): 22 bytes,
// sync A5 5A, CRC-16/CCITT-FALSE. It is the built-in block stream
// description "standcal-22" (BlockFormat::Standard22()); FrameParser and
// EncodeFrame are that description's StreamParser and SampleEncoder with the
// frame's integer fields. Pure, no I/O.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "standcal/drivers/stream_parser.hpp"

namespace standcal::drivers {

// CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, no xorout.
// Check value: "123456789" -> 0x29B1.
uint16_t Crc16CcittFalse(const uint8_t* data, size_t size);

constexpr size_t kFrameSize = 22;
constexpr uint8_t kSync0 = 0xA5;
constexpr uint8_t kSync1 = 0x5A;

struct RawFrame {
  uint32_t counter = 0;
  std::array<int32_t, 3> counts{};
  int16_t temperature_centi_c = 0;
  bool operator==(const RawFrame&) const = default;
};

// sync A5 5A, counter, a1, a2, a3, temperature, crc (all little-endian; CRC over bytes 2..19).
std::array<uint8_t, kFrameSize> EncodeFrame(const RawFrame& frame);

// Incremental parser. Feed() consumes whatever bytes arrived, appends complete
// CRC-valid frames to `out` and keeps at most kFrameSize-1 bytes of a partial
// frame between calls (bounded; never waits for more data). stats():
// bytes fed = 22 * frames_ok + garbage_bytes + Buffered().
class FrameParser {
 public:
  FrameParser();
  void Feed(const uint8_t* data, size_t size, std::vector<RawFrame>& out);
  // Drops the partial frame. With forget_counter the next frame starts a new
  // counter sequence (no gap is counted across the reset), e.g. after a flush.
  void Reset(bool forget_counter = true) { parser_.Reset(forget_counter); }
  const ParserStats& stats() const { return parser_.stats(); }
  size_t Buffered() const { return parser_.Buffered(); }

 private:
  StreamParser parser_;
  std::vector<StreamSample> samples_;
};

}  // namespace standcal::drivers
