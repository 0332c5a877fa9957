// The block stream parser for every description (StreamParser), its writer
// (SampleEncoder), and gap detection from arrival timing (ArrivalGapDetector):
// round trips, resynchronisation, integrity failures, counters, validity,
// every byte accounted for, bounded buffering.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "standcal/config/section.hpp"
#include "standcal/drivers/arrival_gap_detector.hpp"
#include "standcal/drivers/block_frame.hpp"
#include "standcal/drivers/sample_encoder.hpp"
#include "standcal/drivers/stream_parser.hpp"

using namespace standcal;
using namespace standcal::drivers;

namespace {
const std::string kDevices = STANDCAL_DEVICES_DIR;

BlockFormat Shipped(const std::string& file) {
  return BlockFormat::FromYaml(config::Section::LoadFile(kDevices + "/" + file));
}
const char* kFormats[] = {"block-standcal-22.yaml", "block-binary24-crc16modbus.yaml", "block-ascii-nmea-mg.yaml"};

SampleValues Values(uint64_t counter, double a1, double a2, double a3, double t) {
  SampleValues v;
  v.counter = counter;
  v.counts = {a1, a2, a3};
  v.temperature_c = t;
  return v;
}
// A plausible sample k in the units of each format's counts.
SampleValues Sample(const BlockFormat& f, uint64_t k) {
  const bool lines = f.encoding == BlockFormat::Encoding::kLines;
  const double s = lines ? 1.0 : 1000.0;  // mg with decimals, or integer counts
  SampleValues v = Values(k, (12.3456 + static_cast<double>(k % 97)) * s, -3.21 * s - static_cast<double>(k),
                          981.1234 * s, 24.5 + 0.01 * static_cast<double>(k % 7));
  v.status = f.validity.present ? f.validity.value : 0;
  return v;
}
std::vector<uint8_t> Encode(const BlockFormat& f, uint64_t first, uint64_t n) {
  SampleEncoder e(f);
  std::vector<uint8_t> out;
  if (f.encoding == BlockFormat::Encoding::kLines) out.insert(out.end(), f.terminator.begin(), f.terminator.end());
  for (uint64_t k = first; k < first + n; ++k) e.Encode(Sample(f, k), out);
  return out;
}
void CheckAccounted(const StreamParser& p, uint64_t fed) {
  const ParserStats& s = p.stats();
  CHECK(fed == s.bytes_framed + s.garbage_bytes + p.Buffered());
  CHECK(p.Buffered() < p.format().MaxFrameBytes());
}
double Tolerance(const BlockFormat& f, SampleField which) {
  if (f.encoding == BlockFormat::Encoding::kLines) return 0.6 * std::pow(10.0, -f.decimals);
  const FieldSpec& s = f.field(which);
  return IsFloat(s.type) ? 1e-6 : 0.5 * std::abs(s.scale) + 1e-9;
}
}  // namespace

TEST_CASE("every shipped format: samples survive encode -> parse, fed whole or byte by byte", "[stream]") {
  for (const char* file : kFormats) {
    INFO(file);
    const BlockFormat f = Shipped(file);
    const auto bytes = Encode(f, 65530, 40);  // a 16-bit counter wraps inside
    StreamParser whole(f), bytewise(f);
    std::vector<StreamSample> a, b;
    whole.Feed(bytes.data(), bytes.size(), a);
    for (size_t i = 0; i < bytes.size(); ++i) {
      bytewise.Feed(&bytes[i], 1, b);
      CheckAccounted(bytewise, i + 1);
    }
    CheckAccounted(whole, bytes.size());
    REQUIRE(a.size() == 40);
    REQUIRE(b.size() == 40);
    CHECK(whole.stats().frames_ok == 40);
    CHECK(whole.stats().samples_missing == 0);
    CHECK(whole.stats().frames_bad_crc == 0);
    CHECK(whole.Buffered() == 0);
    CHECK(whole.stats().garbage_bytes == (f.encoding == BlockFormat::Encoding::kLines ? f.terminator.size() : 0));
    for (size_t k = 0; k < a.size(); ++k) {
      const SampleValues want = Sample(f, 65530 + k);
      for (int c = 0; c < 3; ++c) {
        CHECK(a[k].counts[c] == Approx(want.counts[c]).margin(Tolerance(f, static_cast<SampleField>(c))));
        CHECK(b[k].counts[c] == a[k].counts[c]);
      }
      CHECK(a[k].has_temperature);
      CHECK(a[k].temperature_c == Approx(want.temperature_c).margin(Tolerance(f, SampleField::kTemperature)));
      // The counter carries on past a narrow counter's wrap (the daemon times samples by it).
      CHECK(a[k].counter - a[0].counter == k);
      CHECK(b[k].counter == a[k].counter);
    }
    if (f.HasCounter()) CHECK(a[0].counter == 65530u % (uint64_t{1} << f.counter_bits));
  }
}

TEST_CASE("every shipped format: garbage is skipped and counted, a corrupted frame fails its check", "[stream]") {
  for (const char* file : kFormats) {
    INFO(file);
    const BlockFormat f = Shipped(file);
    const SampleEncoder e(f);
    std::vector<uint8_t> s = Encode(f, 100, 3);
    const std::vector<uint8_t> garbage = {0x00, 0x41, 0xA5, 0xAA, 0x24, 0xFF, 0x13};
    s.insert(s.end(), garbage.begin(), garbage.end());
    if (f.encoding == BlockFormat::Encoding::kLines) s.insert(s.end(), f.terminator.begin(), f.terminator.end());
    const size_t at = s.size();
    e.Encode(Sample(f, 103), s);
    e.Corrupt(&s[at], s.size() - at);
    const size_t bad_size = s.size() - at;
    for (uint64_t k = 104; k < 107; ++k) e.Encode(Sample(f, k), s);
    StreamParser p(f);
    std::vector<StreamSample> out;
    p.Feed(s.data(), s.size(), out);
    CheckAccounted(p, s.size());
    REQUIRE(out.size() == 6);
    CHECK(p.stats().frames_ok == 6);
    CHECK(p.stats().frames_bad_crc == 1);
    CHECK(p.Buffered() == 0);
    if (f.HasCounter()) {
      CHECK(p.stats().samples_missing == 1);  // sample 103 was lost
      CHECK(out[3].counter == 104);
      CHECK(p.stats().garbage_bytes == garbage.size() + bad_size);
    } else {
      // Lines: the garbage run ends with a terminator, so it is one bad line.
      CHECK(p.stats().garbage_bytes == f.terminator.size() + garbage.size() + f.terminator.size() + bad_size);
    }
  }
}

TEST_CASE("binary: resync inside a false sync, impossible lengths, longer frames, invalid samples", "[stream]") {
  const BlockFormat f = Shipped("block-binary24-crc16modbus.yaml");
  const SampleEncoder e(f);
  SECTION("an impossible length byte is an integrity failure and the parser resyncs") {
    std::vector<uint8_t> s = {0xAA, 0x55, 0xFF};  // total 255 + 5 > max 64
    const size_t prefix = s.size();
    for (uint64_t k = 0; k < 3; ++k) e.Encode(Sample(f, k), s);
    StreamParser p(f);
    std::vector<StreamSample> out;
    p.Feed(s.data(), s.size(), out);
    CHECK(out.size() == 3);
    CHECK(p.stats().frames_bad_crc == 1);
    CHECK(p.stats().garbage_bytes == prefix);
    CheckAccounted(p, s.size());
  }
  SECTION("a longer frame (fields appended after the status byte) is accepted") {
    std::vector<uint8_t> s;
    e.Encode(Sample(f, 5), s);
    REQUIRE(s.size() == 19);
    s.insert(s.begin() + 17, {0x12, 0x34});
    s[2] = 16;  // 21 bytes = 16 + 5
    Checksum crc(f.checksum.spec);
    const uint32_t c = crc.Compute(&s[2], s.size() - 4);
    s[19] = static_cast<uint8_t>(c);
    s[20] = static_cast<uint8_t>(c >> 8);
    StreamParser p(f);
    std::vector<StreamSample> out;
    p.Feed(s.data(), s.size(), out);
    REQUIRE(out.size() == 1);
    CHECK(out[0].counts[0] == Approx(Sample(f, 5).counts[0]).margin(0.5));
    CHECK(p.stats().bytes_framed == 21);
  }
  SECTION("a sample whose status says invalid is dropped and counted, not missing") {
    std::vector<uint8_t> s;
    for (uint64_t k = 0; k < 4; ++k) {
      SampleValues v = Sample(f, k);
      if (k == 2) v.status = 0;
      e.Encode(v, s);
    }
    StreamParser p(f);
    std::vector<StreamSample> out;
    p.Feed(s.data(), s.size(), out);
    CHECK(out.size() == 3);
    CHECK(p.stats().samples_invalid == 1);
    CHECK(p.stats().samples_missing == 0);
    CHECK(p.stats().frames_ok == 3);
    CheckAccounted(p, s.size());
  }
  SECTION("a 16-bit counter: gaps across the wrap, a backwards jump is a restart") {
    std::vector<uint8_t> s;
    for (uint64_t k : {65534u, 65535u, 2u, 3u, 1000u, 10u}) e.Encode(Sample(f, k), s);
    StreamParser p(f);
    std::vector<StreamSample> out;
    p.Feed(s.data(), s.size(), out);
    REQUIRE(out.size() == 6);
    CHECK(p.stats().samples_missing == 2 + 996);  // 0, 1 and 4..999
    CHECK(p.stats().counter_resets == 1);
    CHECK(out[2].counter == 65538u);
  }
}

TEST_CASE("the built-in frame through StreamParser is FrameParser, byte for byte", "[stream]") {
  std::mt19937 rng(7);
  std::vector<uint8_t> s;
  for (uint32_t k = 0; k < 200; ++k) {
    RawFrame f;
    f.counter = k * 3 + (k > 100 ? 5 : 0);
    f.counts = {static_cast<int32_t>(rng()), static_cast<int32_t>(rng()), static_cast<int32_t>(rng())};
    f.temperature_centi_c = static_cast<int16_t>(rng());
    const auto b = EncodeFrame(f);
    s.insert(s.end(), b.begin(), b.end());
    if (k % 13 == 0)
      for (int g = 0; g < 5; ++g) s.push_back(static_cast<uint8_t>(rng()));
    if (k % 17 == 0) s[s.size() - 3] ^= 0x40;
  }
  FrameParser fp;
  StreamParser sp(BlockFormat::Standard22());
  std::vector<RawFrame> a;
  std::vector<StreamSample> b;
  for (size_t at = 0; at < s.size(); at += 37) {
    const size_t n = std::min<size_t>(37, s.size() - at);
    fp.Feed(&s[at], n, a);
    sp.Feed(&s[at], n, b);
  }
  REQUIRE(a.size() == b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    CHECK(a[k].counter == b[k].counter);
    for (int c = 0; c < 3; ++c) CHECK(a[k].counts[c] == b[k].counts[c]);
    CHECK(a[k].temperature_centi_c / 100.0 == Approx(b[k].temperature_c).margin(1e-9));
  }
  CHECK(fp.stats().frames_bad_crc == sp.stats().frames_bad_crc);
  CHECK(fp.stats().garbage_bytes == sp.stats().garbage_bytes);
  CHECK(fp.stats().samples_missing == sp.stats().samples_missing);
  CHECK(fp.stats().frames_bad_crc > 5);
}

TEST_CASE("lines: the first line after a reset is skipped, malformed and long lines are garbage", "[stream]") {
  const BlockFormat f = Shipped("block-ascii-nmea-mg.yaml");
  const SampleEncoder e(f);
  std::vector<uint8_t> one;
  e.Encode(Sample(f, 1), one);
  auto feed = [&](StreamParser& p, const std::string& text, std::vector<StreamSample>& out) {
    p.Feed(reinterpret_cast<const uint8_t*>(text.data()), text.size(), out);
  };
  const std::string line(one.begin(), one.end());
  StreamParser p(f);
  std::vector<StreamSample> out;
  feed(p, line + line, out);  // the first may be a tail: skipped
  CHECK(out.size() == 1);
  CHECK(p.stats().garbage_bytes == line.size());
  feed(p, "$ACC,1,2,3*00\r\n", out);                    // bad checksum
  feed(p, "$ACC,1,2\r\n", out);                         // malformed
  feed(p, "$XYZ" + line.substr(4), out);                // wrong prefix (and checksum)
  feed(p, std::string(300, '7') + "\r\n" + line, out);  // longer than max_line, then a good one
  CHECK(out.size() == 2);
  CHECK(p.stats().frames_bad_crc == 2);
  CHECK(p.Buffered() == 0);
  uint64_t fed = 2 * line.size() + 15 + 10 + line.size() + 302 + line.size();
  CheckAccounted(p, fed);
  // A line cut by Flush/Reset: the partial line is not taken for a sample.
  StreamParser q(f);
  feed(q, "\r\n" + line.substr(0, 20), out);
  q.Reset(true);
  feed(q, line.substr(20) + line, out);
  CHECK(q.stats().frames_ok == 1);
}

TEST_CASE("lines given by a regex, columns, scale and offset", "[stream]") {
  const BlockFormat f = BlockFormat::FromYaml(config::Section::LoadString(R"(name: rx
encoding: lines
regex: 'X=([-+0-9.]+) Y=([-+0-9.]+) Z=([-+0-9.]+) N=([0-9]+)'
fields:
  a1: 1
  a2: {column: 2, scale: 2, offset: 1}
  a3: 3
  counter: 4
counter_bits: 8
)",
                                                                          "rx.yaml"));
  StreamParser p(f);
  std::vector<StreamSample> out;
  const std::string s = "\nX=1.5 Y=-2 Z=9.81 N=254\nX=1 Y=1 Z=1 N=255\nX=1 Y=1 Z=1 N=3\nX=1 Y=1 Z=1 N=abc\n";
  p.Feed(reinterpret_cast<const uint8_t*>(s.data()), s.size(), out);
  REQUIRE(out.size() == 3);
  CHECK(out[0].counts[0] == 1.5);
  CHECK(out[0].counts[1] == -3.0);  // -2 * 2 + 1
  CHECK(out[0].counts[2] == Approx(9.81));
  CHECK(out[2].counter == 259u);  // 255 -> 3 over the 8-bit wrap
  CHECK(p.stats().samples_missing == 3);
  CHECK(EncodeProblem(f) != "");  // a regex format cannot be written
}

TEST_CASE("gaps from arrival timing: no false gaps from bursts, jitter or a clock off by 0.02 %", "[stream][gaps]") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(0, 0.015);
  for (double ppm : {-200.0, 0.0, 200.0}) {
    INFO("device clock off by " << ppm << " ppm");
    ArrivalGapDetector d(100, 0.5);
    const double period = 0.01 * (1 + ppm * 1e-6);
    uint64_t missing = 0;
    size_t k = 0;
    for (double t = 0; t < 600; t += 0.05) {  // reads every 50 ms, 600 s
      const double now = t + jitter(rng);
      size_t n = 0;
      while (k * period <= now - 0.001) ++k, ++n;  // samples that have arrived by now
      missing += d.Arrived(now, n);
    }
    CHECK(missing == 0);
  }
}

TEST_CASE("gaps from arrival timing: lost samples are counted once, a late burst is not", "[stream][gaps]") {
  SECTION("7 samples lost") {
    ArrivalGapDetector d(100, 0.5);
    uint64_t missing = 0;
    for (int k = 0; k < 3000; ++k) {
      if (k >= 1000 && k < 1007) continue;
      missing += d.Arrived(k * 0.01 + 0.002, 1);
    }
    CHECK(missing == 7);
  }
  SECTION("a 300 ms stall of the reader, then everything at once") {
    ArrivalGapDetector d(100, 0.5);
    uint64_t missing = 0;
    for (int k = 0; k < 1000; ++k) missing += d.Arrived(k * 0.01, 1);
    missing += d.Arrived(10.3, 31);  // samples 1000..1030
    for (int k = 1031; k < 2000; ++k) missing += d.Arrived(k * 0.01, 1);
    CHECK(missing == 0);
  }
  SECTION("a stream that pauses for a second looks like lost samples (the guarantee lost without a counter)") {
    ArrivalGapDetector d(100, 0.5);
    uint64_t missing = 0;
    for (int k = 0; k < 1000; ++k) missing += d.Arrived(k * 0.01, 1);
    for (int k = 1000; k < 2000; ++k) missing += d.Arrived(1.0 + k * 0.01, 1);
    CHECK(missing == 100);
  }
}

TEST_CASE("lines without a counter: StreamParser counts missing lines and numbers the samples after them",
          "[stream][gaps]") {
  const BlockFormat f = Shipped("block-ascii-nmea-mg.yaml");
  const SampleEncoder e(f);
  StreamParser p(f, 100, 0.5);
  std::vector<StreamSample> out;
  const std::string term = "\r\n";
  p.Feed(reinterpret_cast<const uint8_t*>(term.data()), term.size(), out, 0);
  for (int k = 0; k < 300; ++k) {
    if (k >= 100 && k < 112) continue;  // 12 lines lost on the wire
    std::vector<uint8_t> b;
    e.Encode(Sample(f, k), b);
    p.Feed(b.data(), b.size(), out, k * 0.01);
  }
  CHECK(p.stats().samples_missing == 12);
  REQUIRE(out.size() == 288);
  CHECK(out.back().counter - out.front().counter == 299);  // later samples numbered past the gap
  p.Reset(true);                                           // a deliberate flush forgets the timing
  std::vector<uint8_t> b;
  e.Encode(Sample(f, 0), b);
  p.Feed(reinterpret_cast<const uint8_t*>(term.data()), term.size(), out, 100);
  p.Feed(b.data(), b.size(), out, 100);
  CHECK(p.stats().samples_missing == 12);
}
