#pragma once
// Accelerometer block frame codec (docs/protocols.md §2). Pure, no I/O: used by
// SerialBlock and by the simulator (which encodes with EncodeFrame).
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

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

struct ParserStats {
  uint64_t frames_ok = 0;
  uint64_t frames_bad_crc = 0;
  // Bytes consumed that were not part of a valid frame: bytes skipped while
  // hunting for sync, including the sync word of a frame dropped for a bad CRC.
  // Invariant: bytes fed = 22 * frames_ok + garbage_bytes + Buffered().
  uint64_t garbage_bytes = 0;
  uint64_t samples_missing = 0;   // sum of gaps in `counter` (wrap-aware)
  uint64_t counter_resets = 0;    // counter jumped backwards (device restart): gap not counted
};

// Incremental parser. Feed() consumes whatever bytes arrived, appends complete
// CRC-valid frames to `out` and keeps at most kFrameSize-1 bytes of a partial
// frame between calls (bounded; never waits for more data).
class FrameParser {
 public:
  void Feed(const uint8_t* data, size_t size, std::vector<RawFrame>& out);
  // Drops the partial frame. With forget_counter the next frame starts a new
  // counter sequence (no gap is counted across the reset), e.g. after a flush.
  void Reset(bool forget_counter = true);
  const ParserStats& stats() const { return stats_; }
  size_t Buffered() const { return len_; }

 private:
  void Process(std::vector<RawFrame>& out);
  void Accept(const RawFrame& f, std::vector<RawFrame>& out);

  // Holds at most one frame's worth of bytes plus one chunk being scanned.
  static constexpr size_t kChunk = 1024;
  std::array<uint8_t, kFrameSize + kChunk> buf_{};
  size_t len_ = 0;
  bool have_last_ = false;
  uint32_t last_counter_ = 0;
  ParserStats stats_;
};

}  // namespace standcal::drivers
