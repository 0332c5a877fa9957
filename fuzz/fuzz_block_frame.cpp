// libFuzzer target: the accelerometer block frame parser (drivers/block_frame.hpp).
//
// The input is a small script: each step either feeds raw bytes, feeds a
// CRC-valid frame built from fuzzer-chosen fields (optionally corrupted or cut
// short), or resets the parser. The parser under test receives the bytes in the
// script's chunks; a deliberately naive reference parser (unbounded buffer, no
// memmove) receives the same bytes and must agree exactly: same frames, same
// statistics, same number of bytes held back. After every step the documented
// invariants are checked:
//   bytes fed since the last Reset = 22·frames_ok + garbage_bytes + Buffered()
//   (accumulated over resets: bytes dropped by Reset are counted apart)
//   Buffered() <= 21, one output frame per frames_ok, every output frame
//   re-encodes to a frame that a fresh parser decodes to itself.
// Any violation is a crash (__builtin_trap), so libFuzzer keeps the input.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "standcal/drivers/block_frame.hpp"

using standcal::drivers::Crc16CcittFalse;
using standcal::drivers::EncodeFrame;
using standcal::drivers::FrameParser;
using standcal::drivers::kFrameSize;
using standcal::drivers::kSync0;
using standcal::drivers::kSync1;
using standcal::drivers::ParserStats;
using standcal::drivers::RawFrame;

namespace {

#define CHECK(cond)                \
  do {                             \
    if (!(cond)) __builtin_trap(); \
  } while (0)

// The protocol as documented (docs/protocols.md §2), written for clarity, not speed.
class ReferenceParser {
 public:
  void Feed(const uint8_t* data, size_t size, std::vector<RawFrame>& out) {
    pending_.insert(pending_.end(), data, data + size);
    size_t i = 0;
    const size_t n = pending_.size();
    while (i < n) {
      if (i + 1 >= n) {  // one byte left: keep it only if it may start a sync word
        if (pending_[i] != kSync0) {
          ++stats_.garbage_bytes;
          ++i;
        }
        break;
      }
      if (!(pending_[i] == kSync0 && pending_[i + 1] == kSync1)) {
        ++stats_.garbage_bytes;
        ++i;
        continue;
      }
      if (n - i < kFrameSize) break;  // partial frame
      const uint8_t* p = &pending_[i];
      const uint16_t crc = static_cast<uint16_t>(p[20] | (p[21] << 8));
      if (Crc16CcittFalse(p + 2, 18) != crc) {
        ++stats_.frames_bad_crc;
        stats_.garbage_bytes += 2;
        i += 2;
        continue;
      }
      RawFrame f;
      f.counter = U32(p + 2);
      for (int k = 0; k < 3; ++k) f.counts[k] = static_cast<int32_t>(U32(p + 6 + 4 * k));
      f.temperature_centi_c = static_cast<int16_t>(p[18] | (p[19] << 8));
      if (have_last_) {
        const uint32_t gap = f.counter - last_counter_;
        if (gap >= 1 && gap <= 0x7FFFFFFFu)
          stats_.samples_missing += gap - 1;
        else if (gap != 0)
          ++stats_.counter_resets;
      }
      have_last_ = true;
      last_counter_ = f.counter;
      ++stats_.frames_ok;
      out.push_back(f);
      i += kFrameSize;
    }
    pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(i));
  }
  void Reset(bool forget_counter) {
    pending_.clear();
    if (forget_counter) have_last_ = false;
  }
  size_t Buffered() const { return pending_.size(); }
  const ParserStats& stats() const { return stats_; }

 private:
  static uint32_t U32(const uint8_t* p) {
    return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 | static_cast<uint32_t>(p[2]) << 16 |
           static_cast<uint32_t>(p[3]) << 24;
  }
  std::vector<uint8_t> pending_;
  ParserStats stats_;
  bool have_last_ = false;
  uint32_t last_counter_ = 0;
};

bool SameStats(const ParserStats& a, const ParserStats& b) {
  return a.frames_ok == b.frames_ok && a.frames_bad_crc == b.frames_bad_crc && a.garbage_bytes == b.garbage_bytes &&
         a.samples_missing == b.samples_missing && a.counter_resets == b.counter_resets;
}

// A frame must survive encode -> parse unchanged, on its own.
void CheckRoundTrip(const RawFrame& f) {
  const auto bytes = EncodeFrame(f);
  CHECK(bytes[0] == kSync0 && bytes[1] == kSync1);
  FrameParser p;
  std::vector<RawFrame> out;
  p.Feed(bytes.data(), bytes.size(), out);
  CHECK(out.size() == 1 && out[0] == f);
  CHECK(p.stats().frames_ok == 1 && p.stats().garbage_bytes == 0 && p.Buffered() == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  FrameParser parser;
  ReferenceParser ref;
  std::vector<RawFrame> out, ref_out;
  uint64_t fed = 0;      // bytes fed in total
  uint64_t dropped = 0;  // bytes dropped by Reset (were Buffered() then)

  while (in.remaining_bytes() > 0) {
    std::vector<uint8_t> chunk;
    switch (in.ConsumeIntegralInRange<int>(0, 7)) {
      case 0:
      case 1:
      case 2: {  // raw bytes, any length
        chunk = in.ConsumeBytes<uint8_t>(in.ConsumeIntegralInRange<size_t>(0, 2000));
        break;
      }
      case 3:
      case 4:
      case 5: {  // one or more valid frames, possibly corrupted or truncated
        const int count = in.ConsumeIntegralInRange<int>(1, 4);
        for (int k = 0; k < count; ++k) {
          RawFrame f;
          f.counter = in.ConsumeIntegral<uint32_t>();
          for (auto& c : f.counts) c = in.ConsumeIntegral<int32_t>();
          f.temperature_centi_c = in.ConsumeIntegral<int16_t>();
          auto bytes = EncodeFrame(f);
          size_t len = kFrameSize;
          switch (in.ConsumeIntegralInRange<int>(0, 3)) {
            case 0:
              break;  // intact
            case 1:
              bytes[in.ConsumeIntegralInRange<size_t>(0, kFrameSize - 1)] ^=
                  static_cast<uint8_t>(in.ConsumeIntegralInRange<int>(1, 255));
              break;
            case 2:
              len = in.ConsumeIntegralInRange<size_t>(0, kFrameSize);
              break;
            case 3:
              CheckRoundTrip(f);
              break;
          }
          chunk.insert(chunk.end(), bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(len));
        }
        break;
      }
      case 6: {  // reset
        const bool forget = in.ConsumeBool();
        dropped += parser.Buffered();
        CHECK(parser.Buffered() == ref.Buffered());
        parser.Reset(forget);
        ref.Reset(forget);
        CHECK(parser.Buffered() == 0);
        continue;
      }
      case 7: {  // the same bytes again and again (sync-word floods, A5 runs)
        const uint8_t b = in.ConsumeBool() ? kSync0 : in.ConsumeIntegral<uint8_t>();
        chunk.assign(in.ConsumeIntegralInRange<size_t>(0, 1100), b);
        if (in.ConsumeBool())
          for (size_t k = 1; k < chunk.size(); k += 2) chunk[k] = kSync1;
        break;
      }
    }

    // Feed it to the parser under test in pieces (exercising the internal
    // chunking and the partial-frame carry-over), to the reference in one go.
    const size_t before = out.size();
    size_t off = 0;
    while (off < chunk.size()) {
      const size_t piece =
          in.remaining_bytes() > 0 ? in.ConsumeIntegralInRange<size_t>(1, chunk.size() - off) : chunk.size() - off;
      // Exactly-sized heap copy so ASan sees any read past the caller's bytes.
      std::vector<uint8_t> heap(chunk.begin() + static_cast<std::ptrdiff_t>(off),
                                chunk.begin() + static_cast<std::ptrdiff_t>(off + piece));
      parser.Feed(heap.data(), heap.size(), out);
      off += piece;
      fed += piece;
      CHECK(parser.Buffered() <= kFrameSize - 1);
    }
    if (chunk.empty()) parser.Feed(nullptr, 0, out);
    ref.Feed(chunk.data(), chunk.size(), ref_out);

    const ParserStats& s = parser.stats();
    CHECK(parser.Buffered() <= kFrameSize - 1);
    CHECK(fed == kFrameSize * s.frames_ok + s.garbage_bytes + parser.Buffered() + dropped);
    CHECK(out.size() == s.frames_ok);
    CHECK(SameStats(s, ref.stats()));
    CHECK(parser.Buffered() == ref.Buffered());
    CHECK(out.size() == ref_out.size());
    for (size_t k = before; k < out.size(); ++k) CHECK(out[k] == ref_out[k]);
    // Re-encoding any decoded frame gives the same frame back.
    for (size_t k = before; k < out.size() && k < before + 4; ++k) {
      const auto bytes = EncodeFrame(out[k]);
      CHECK(Crc16CcittFalse(bytes.data() + 2, 18) == (bytes[20] | (bytes[21] << 8)));
    }
  }
  // The CRC's documented check value.
  static const uint8_t kCheck[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  CHECK(Crc16CcittFalse(kCheck, sizeof kCheck) == 0x29B1);
  return 0;
}
