#pragma once
// The incremental parser of a block stream described by a BlockFormat
// (docs/protocols.md §4): binary frames or ASCII lines. Pure, no I/O.
//
// For every description it keeps the properties of the original frame
// parser: it resynchronises (hunts for the sync bytes, or the next line
// terminator), counts garbage, integrity failures and missing samples,
// accounts for every byte fed, keeps at most one frame's worth of bytes
// between calls and never waits for more.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "standcal/drivers/accelerometer_block.hpp"
#include "standcal/drivers/arrival_gap_detector.hpp"
#include "standcal/drivers/block_format.hpp"
#include "standcal/drivers/checksum.hpp"

namespace standcal::drivers {

namespace detail {
class LineRegex;
}

struct StreamSample {
  // The device's counter carried on past its wrap to 32 bits (a 16-bit
  // counter keeps counting at 65536), or without a counter the running
  // index of the sample, missing samples included once they are confirmed.
  uint32_t counter = 0;
  std::array<double, 3> counts{};  // raw * scale + offset per channel
  double temperature_c = 0;
  bool has_temperature = false;
  // What the parser dropped since the previous sample it returned (bad
  // frames, invalid ones, garbage bytes): why the counter has a gap here.
  LossesBefore losses;
};

struct ParserStats {
  uint64_t frames_ok = 0;
  // Frames dropped by their integrity check: a bad checksum, or (length-
  // prefixed frames) a length outside [length.min, length.max].
  uint64_t frames_bad_crc = 0;
  // Bytes consumed that were not part of an intact frame: bytes skipped while
  // hunting for sync, a frame's first byte when its check failed, malformed
  // lines, the partial line before the first terminator after a reset.
  // Invariant: bytes fed = bytes_framed + garbage_bytes + Buffered().
  uint64_t garbage_bytes = 0;
  uint64_t samples_missing = 0;  // gaps in the counter (wrap-aware), or from arrival timing
  uint64_t counter_gaps = 0;     // how many gaps (each one or more samples)
  uint64_t counter_resets = 0;   // counter jumped backwards (device restart): gap not counted
  uint64_t samples_invalid = 0;  // intact frames whose status said invalid: dropped
  uint64_t bytes_framed = 0;     // bytes of intact frames (valid or flagged invalid)
};

class StreamParser {
 public:
  // nominal_rate_hz: samples per second of host time, used only by formats
  // without a counter to find gaps (0: no gap detection); confirm_s: how
  // long a deficit must persist to count (ArrivalGapDetector).
  explicit StreamParser(BlockFormat format, double nominal_rate_hz = 0, double confirm_s = 0.5);
  // Consumes the bytes, appends the samples of complete intact valid frames.
  // `arrival_s`: host time the bytes arrived (seconds, any fixed origin).
  void Feed(const uint8_t* data, size_t size, std::vector<StreamSample>& out, double arrival_s = 0);
  // Drops the partial frame (a line format then discards up to the next
  // terminator). With forget_counter the next frame starts a new counter
  // sequence (no gap is counted across the reset), e.g. after a flush.
  void Reset(bool forget_counter = true);
  const ParserStats& stats() const { return stats_; }
  size_t Buffered() const { return len_; }
  const BlockFormat& format() const { return f_; }

 private:
  void ProcessBinary(std::vector<StreamSample>& out);
  void ProcessLines(std::vector<StreamSample>& out);
  // An intact frame: counts its counter, drops it if flagged invalid.
  void Accept(StreamSample s, bool has_counter_value, uint64_t counter_raw, uint64_t status,
              std::vector<StreamSample>& out);
  enum class LineResult { kOk, kBadChecksum, kMalformed };
  LineResult ParseLine(const char* line, size_t n, StreamSample& s, uint64_t& counter, uint64_t& status) const;

  BlockFormat f_;
  Checksum checksum_;
  std::shared_ptr<const detail::LineRegex> regex_;  // compiled once (lines with a regex)
  std::vector<uint8_t> buf_;
  size_t len_ = 0;
  size_t max_frame_ = 0;
  bool hunting_line_ = true;  // lines: skip to the next terminator first
  bool have_last_ = false;
  uint64_t last_counter_ = 0;
  uint32_t extended_ = 0;
  uint32_t next_index_ = 0;  // formats without a counter
  uint64_t arrived_ = 0;     // intact frames in the current Feed
  bool detect_gaps_ = false;
  ArrivalGapDetector gaps_;
  ParserStats stats_;
  ParserStats at_last_sample_;  // the counters when the previous sample was returned (its LossesBefore)
};

// Decodes one binary field (FieldBytes(type) bytes at p) to its raw value.
double DecodeField(const uint8_t* p, FieldType type, ByteOrder order);
uint64_t DecodeUnsigned(const uint8_t* p, size_t bytes, ByteOrder order);

}  // namespace standcal::drivers
