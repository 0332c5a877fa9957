// libFuzzer target: the generic block stream parser (StreamParser) for every
// shipped description (config/devices/block-*.yaml), and the arrival-timing
// gap detector of formats without a counter.
//
// The input picks a format and is then a script, as fuzz_block_frame's: raw
// bytes; intact samples written by SampleEncoder from fuzzer-chosen values,
// possibly corrupted (Corrupt(), or a byte flipped) or cut short; floods of
// one byte (sync bytes, terminators); resets. The parser under test gets the
// bytes in fuzzer-chosen pieces, a second parser gets each step in one piece:
// both must agree exactly (samples, statistics, bytes held back), so the
// partial-frame carry-over and the internal chunking cannot change a result.
// After every step:
//   bytes fed (since the last reset) = bytes_framed + garbage_bytes + Buffered()
//   Buffered() < MaxFrameBytes(), one sample out per frames_ok,
//   finite sample values, counters of a counter format never go backwards
//   without a counter reset being counted;
// and an intact sample written on its own parses back to itself. Any
// violation is a crash (__builtin_trap), so libFuzzer keeps the input.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_check.hpp"
#include "standcal/config/section.hpp"
#include "standcal/drivers/arrival_gap_detector.hpp"
#include "standcal/drivers/sample_encoder.hpp"
#include "standcal/drivers/stream_parser.hpp"

using namespace standcal;
using namespace standcal::drivers;

namespace {

std::vector<BlockFormat> LoadFormats() {
  std::vector<BlockFormat> v;
  for (const char* f : {"block-standcal-22.yaml", "block-binary24-crc16modbus.yaml", "block-ascii-nmea-mg.yaml"})
    v.push_back(BlockFormat::FromYaml(config::Section::LoadFile(std::string(STANDCAL_DEVICES_DIR) + "/" + f)));
  return v;
}

bool SameStats(const ParserStats& a, const ParserStats& b) {
  return a.frames_ok == b.frames_ok && a.frames_bad_crc == b.frames_bad_crc && a.garbage_bytes == b.garbage_bytes &&
         a.samples_missing == b.samples_missing && a.counter_resets == b.counter_resets &&
         a.samples_invalid == b.samples_invalid && a.bytes_framed == b.bytes_framed;
}
bool SameSample(const StreamSample& a, const StreamSample& b) {
  return a.counter == b.counter && a.counts == b.counts && a.has_temperature == b.has_temperature &&
         (a.temperature_c == b.temperature_c || (std::isnan(a.temperature_c) && std::isnan(b.temperature_c)));
}

SampleValues Values(FuzzedDataProvider& in, const BlockFormat& f) {
  SampleValues v;
  v.counter = in.ConsumeIntegral<uint32_t>();
  const bool lines = f.encoding == BlockFormat::Encoding::kLines;
  for (auto& c : v.counts)
    c = lines ? in.ConsumeFloatingPointInRange<double>(-1e6, 1e6) : static_cast<double>(in.ConsumeIntegral<int32_t>());
  v.temperature_c = in.ConsumeFloatingPointInRange<double>(-100, 100);
  v.status = in.ConsumeBool() ? f.validity.value : in.ConsumeIntegral<uint8_t>();
  return v;
}

// One sample written alone parses back to one sample with its values.
void CheckRoundTrip(const BlockFormat& f, const SampleEncoder& e, const SampleValues& v) {
  std::vector<uint8_t> b;
  if (f.encoding == BlockFormat::Encoding::kLines) b.assign(f.terminator.begin(), f.terminator.end());
  e.Encode(v, b);
  StreamParser p(f);
  std::vector<StreamSample> out;
  p.Feed(b.data(), b.size(), out);
  const bool valid = !f.validity.present || (v.status & f.validity.mask) == f.validity.value;
  CHECK(out.size() == (valid ? 1u : 0u));
  CHECK(p.stats().frames_bad_crc == 0 && p.Buffered() == 0);
  if (!valid) return;
  if (f.HasCounter()) CHECK(out[0].counter == (v.counter & ((uint64_t{1} << f.counter_bits) - 1)));
  for (int c = 0; c < 3; ++c) {
    const FieldSpec& s = f.fields[static_cast<size_t>(c)];
    if (f.encoding == BlockFormat::Encoding::kLines) {
      CHECK(std::fabs(out[0].counts[c] - v.counts[c]) <= std::pow(10.0, -f.decimals));
    } else if (!IsFloat(s.type)) {
      const double lo = IsSigned(s.type) ? -std::ldexp(1.0, static_cast<int>(FieldBytes(s.type) * 8) - 1) : 0;
      const double hi = std::ldexp(1.0, static_cast<int>(FieldBytes(s.type) * 8) - (IsSigned(s.type) ? 1 : 0)) - 1;
      const double raw = std::fmin(hi, std::fmax(lo, std::round((v.counts[c] - s.offset_value) / s.scale)));
      CHECK(out[0].counts[c] == raw * s.scale + s.offset_value);  // saturated, never wrapped
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::vector<BlockFormat> kFormats = LoadFormats();
  FuzzedDataProvider in(data, size);
  const BlockFormat& f = kFormats[in.ConsumeIntegralInRange<size_t>(0, kFormats.size() - 1)];
  const SampleEncoder enc(f);
  StreamParser parser(f), whole(f);
  std::vector<StreamSample> out, whole_out;
  uint64_t fed = 0, dropped = 0;
  uint32_t last_counter = 0;
  bool have_counter = false;
  uint64_t resets_seen = 0;

  while (in.remaining_bytes() > 0) {
    std::vector<uint8_t> chunk;
    switch (in.ConsumeIntegralInRange<int>(0, 7)) {
      case 0:
      case 1:
        chunk = in.ConsumeBytes<uint8_t>(in.ConsumeIntegralInRange<size_t>(0, 2000));
        break;
      case 2:
      case 3:
      case 4: {
        const int n = in.ConsumeIntegralInRange<int>(1, 4);
        for (int k = 0; k < n; ++k) {
          const SampleValues v = Values(in, f);
          const size_t at = chunk.size();
          enc.Encode(v, chunk);
          const size_t len = chunk.size() - at;
          switch (in.ConsumeIntegralInRange<int>(0, 4)) {
            case 0:
              break;
            case 1:
              enc.Corrupt(&chunk[at], len);
              break;
            case 2:
              chunk[at + in.ConsumeIntegralInRange<size_t>(0, len - 1)] ^=
                  static_cast<uint8_t>(in.ConsumeIntegralInRange<int>(1, 255));
              break;
            case 3:
              chunk.resize(at + in.ConsumeIntegralInRange<size_t>(0, len));
              break;
            case 4:
              CheckRoundTrip(f, enc, v);
              break;
          }
        }
        break;
      }
      case 5: {
        const bool forget = in.ConsumeBool();
        CHECK(parser.Buffered() == whole.Buffered());
        dropped += parser.Buffered();
        parser.Reset(forget);
        whole.Reset(forget);
        if (forget) have_counter = false;
        continue;
      }
      case 6: {
        static const uint8_t kInteresting[] = {0xA5, 0x5A, 0xAA, 0x55, '\r', '\n', '$', '*', ','};
        const uint8_t b =
            in.ConsumeBool() ? kInteresting[in.ConsumeIntegralInRange<size_t>(0, 8)] : in.ConsumeIntegral<uint8_t>();
        chunk.assign(in.ConsumeIntegralInRange<size_t>(0, 1100), b);
        break;
      }
      case 7: {  // the arrival-timing detector on its own: never counts more than could have been sent
        ArrivalGapDetector d(in.ConsumeFloatingPointInRange<double>(1, 10000),
                             in.ConsumeFloatingPointInRange<double>(0.01, 2));
        double t = 0;
        uint64_t got = 0, missing = 0;
        const int n = in.ConsumeIntegralInRange<int>(0, 200);
        for (int k = 0; k < n; ++k) {
          t += in.ConsumeFloatingPointInRange<double>(0, 1);
          const uint64_t m = in.ConsumeIntegralInRange<uint64_t>(0, 50);
          got += m;
          missing += d.Arrived(t, m);
        }
        CHECK(missing <= static_cast<uint64_t>(1e4 * t + 1) + got);
        continue;
      }
    }
    const size_t before = out.size();
    size_t off = 0;
    while (off < chunk.size()) {
      const size_t piece =
          in.remaining_bytes() > 0 ? in.ConsumeIntegralInRange<size_t>(1, chunk.size() - off) : chunk.size() - off;
      std::vector<uint8_t> heap(chunk.begin() + static_cast<std::ptrdiff_t>(off),
                                chunk.begin() + static_cast<std::ptrdiff_t>(off + piece));
      parser.Feed(heap.data(), heap.size(), out);
      off += piece;
      fed += piece;
      CHECK(parser.Buffered() < f.MaxFrameBytes());
    }
    whole.Feed(chunk.data(), chunk.size(), whole_out);

    const ParserStats& s = parser.stats();
    CHECK(fed == s.bytes_framed + s.garbage_bytes + parser.Buffered() + dropped);
    CHECK(out.size() == s.frames_ok);
    CHECK(SameStats(s, whole.stats()));
    CHECK(parser.Buffered() == whole.Buffered());
    CHECK(out.size() == whole_out.size());
    for (size_t k = before; k < out.size(); ++k) {
      CHECK(SameSample(out[k], whole_out[k]));
      for (double c : out[k].counts) CHECK(std::isfinite(c));
      if (f.HasCounter()) {
        // Extended counters only move forward, except across a counted restart.
        if (have_counter && out[k].counter - last_counter >= 0x80000000u) CHECK(s.counter_resets > resets_seen);
        last_counter = out[k].counter;
        have_counter = true;
      }
    }
    resets_seen = s.counter_resets;
  }
  return 0;
}
