// Block frame codec: CRC, encoding, incremental parsing, resync, counters.
#include <catch2/catch.hpp>

#include <cstring>
#include <random>
#include <vector>

#include "standcal/drivers/block_frame.hpp"

using namespace standcal::drivers;

namespace {
RawFrame MakeFrame(uint32_t counter) {
  RawFrame f;
  f.counter = counter;
  f.counts = {static_cast<int32_t>(counter * 7 - 1000000), -9810000 + static_cast<int32_t>(counter),
              static_cast<int32_t>(0x7FFFFFF0)};
  f.temperature_centi_c = static_cast<int16_t>(-1234 + static_cast<int>(counter % 100));
  return f;
}
void Append(std::vector<uint8_t>& s, const RawFrame& f) {
  auto b = EncodeFrame(f);
  s.insert(s.end(), b.begin(), b.end());
}
}  // namespace

TEST_CASE("CRC-16/CCITT-FALSE check value", "[block_frame]") {
  const char* check = "123456789";
  REQUIRE(Crc16CcittFalse(reinterpret_cast<const uint8_t*>(check), 9) == 0x29B1);
  REQUIRE(Crc16CcittFalse(nullptr, 0) == 0xFFFF);
}

TEST_CASE("frame layout is as documented", "[block_frame]") {
  RawFrame f;
  f.counter = 0x04030201;
  f.counts = {1, -1, 0x11223344};
  f.temperature_centi_c = -2;
  auto b = EncodeFrame(f);
  REQUIRE(b.size() == kFrameSize);
  CHECK(b[0] == 0xA5);
  CHECK(b[1] == 0x5A);
  CHECK(b[2] == 0x01);
  CHECK(b[5] == 0x04);
  CHECK(b[6] == 0x01);
  CHECK(b[10] == 0xFF);
  CHECK(b[13] == 0xFF);
  CHECK(b[14] == 0x44);
  CHECK(b[17] == 0x11);
  CHECK(b[18] == 0xFE);
  CHECK(b[19] == 0xFF);
  const uint16_t crc = Crc16CcittFalse(&b[2], 18);
  CHECK(b[20] == (crc & 0xFF));
  CHECK(b[21] == (crc >> 8));
}

TEST_CASE("frame round trip", "[block_frame]") {
  FrameParser p;
  std::vector<RawFrame> out;
  for (uint32_t c : {0u, 1u, 2u}) {
    auto b = EncodeFrame(MakeFrame(c));
    p.Feed(b.data(), b.size(), out);
  }
  REQUIRE(out.size() == 3);
  for (uint32_t c = 0; c < 3; ++c) CHECK(out[c] == MakeFrame(c));
  CHECK(p.stats().frames_ok == 3);
  CHECK(p.stats().garbage_bytes == 0);
  CHECK(p.stats().samples_missing == 0);
  CHECK(p.Buffered() == 0);
}

TEST_CASE("garbage prefix is skipped and counted", "[block_frame]") {
  std::vector<uint8_t> s = {0x00, 0xA5, 0x11, 0x5A, 0xFF, 0xA5};  // includes lone sync halves
  Append(s, MakeFrame(10));
  Append(s, MakeFrame(11));
  FrameParser p;
  std::vector<RawFrame> out;
  p.Feed(s.data(), s.size(), out);
  REQUIRE(out.size() == 2);
  CHECK(out[0] == MakeFrame(10));
  CHECK(p.stats().garbage_bytes == 6);
  CHECK(p.stats().frames_bad_crc == 0);
}

TEST_CASE("split feeds: byte by byte and random chunks give the same frames", "[block_frame]") {
  std::vector<uint8_t> s;
  for (uint32_t c = 100; c < 150; ++c) {
    Append(s, MakeFrame(c));
    if (c % 7 == 0) s.push_back(0x42);  // some garbage between frames
  }
  SECTION("byte by byte") {
    FrameParser p;
    std::vector<RawFrame> out;
    for (uint8_t byte : s) {
      p.Feed(&byte, 1, out);
      REQUIRE(p.Buffered() < kFrameSize);
    }
    REQUIRE(out.size() == 50);
    for (uint32_t i = 0; i < 50; ++i) CHECK(out[i] == MakeFrame(100 + i));
    CHECK(p.stats().garbage_bytes == 7);
  }
  SECTION("random chunks") {
    std::mt19937 rng(3);
    FrameParser p;
    std::vector<RawFrame> out;
    size_t i = 0;
    while (i < s.size()) {
      size_t n = std::min<size_t>(rng() % 40, s.size() - i);
      p.Feed(s.data() + i, n, out);
      i += n;
    }
    REQUIRE(out.size() == 50);
    CHECK(out.back() == MakeFrame(149));
  }
  SECTION("one big feed larger than the internal buffer") {
    std::vector<uint8_t> big;
    for (int rep = 0; rep < 200; ++rep) big.insert(big.end(), s.begin(), s.end());
    FrameParser p;
    std::vector<RawFrame> out;
    p.Feed(big.data(), big.size(), out);
    CHECK(out.size() == 50 * 200);
    CHECK(p.stats().garbage_bytes == 7 * 200);
    CHECK(p.Buffered() == 0);
  }
}

TEST_CASE("bad CRC is counted and the parser resynchronises", "[block_frame]") {
  std::vector<uint8_t> s;
  Append(s, MakeFrame(1));
  auto bad = EncodeFrame(MakeFrame(2));
  bad[9] ^= 0x01;  // payload bit flip
  s.insert(s.end(), bad.begin(), bad.end());
  Append(s, MakeFrame(3));
  FrameParser p;
  std::vector<RawFrame> out;
  p.Feed(s.data(), s.size(), out);
  REQUIRE(out.size() == 2);
  CHECK(out[1] == MakeFrame(3));
  CHECK(p.stats().frames_bad_crc == 1);
  CHECK(p.stats().samples_missing == 1);  // counter 2 never arrived
  CHECK(p.stats().garbage_bytes == kFrameSize);
}

TEST_CASE("false sync word inside garbage: resync starts after it, not after 22 bytes", "[block_frame]") {
  // A false sync word followed by a real frame starting 5 bytes later: a parser
  // that skipped the whole 22-byte false frame would lose the real frame.
  std::vector<uint8_t> s = {0xA5, 0x5A, 0x01, 0x02, 0x03};
  Append(s, MakeFrame(77));
  Append(s, MakeFrame(78));
  FrameParser p;
  std::vector<RawFrame> out;
  p.Feed(s.data(), s.size(), out);
  REQUIRE(out.size() == 2);
  CHECK(out[0] == MakeFrame(77));
  CHECK(p.stats().frames_bad_crc == 1);
  CHECK(p.stats().garbage_bytes == 5);
}

TEST_CASE("counter gaps are counted, including across the wrap", "[block_frame]") {
  FrameParser p;
  std::vector<RawFrame> out;
  auto feed = [&](uint32_t c) {
    auto b = EncodeFrame(MakeFrame(c));
    p.Feed(b.data(), b.size(), out);
  };
  feed(0xFFFFFFFDu);
  feed(0xFFFFFFFEu);
  CHECK(p.stats().samples_missing == 0);
  feed(1u);  // 0xFFFFFFFF and 0 missing
  CHECK(p.stats().samples_missing == 2);
  feed(2u);
  CHECK(p.stats().samples_missing == 2);
  feed(10u);
  CHECK(p.stats().samples_missing == 9);
  feed(3u);  // backwards: a device restart, not 4 billion lost samples
  CHECK(p.stats().samples_missing == 9);
  CHECK(p.stats().counter_resets == 1);
  p.Reset(true);
  feed(500u);  // after a deliberate flush no gap is counted
  CHECK(p.stats().samples_missing == 9);
  CHECK(p.stats().frames_ok == 7);
}

TEST_CASE("byte accounting invariant holds for random streams", "[block_frame]") {
  std::mt19937 rng(11);
  std::vector<uint8_t> s;
  uint64_t good = 0;
  for (uint32_t c = 0; c < 300; ++c) {
    auto b = EncodeFrame(MakeFrame(c));
    if (rng() % 10 == 0)
      b[2 + rng() % 20] ^= 0x80;  // corrupt
    else
      ++good;
    s.insert(s.end(), b.begin(), b.end());
    for (unsigned g = rng() % 3; g > 0; --g) s.push_back(static_cast<uint8_t>(rng()));
  }
  FrameParser p;
  std::vector<RawFrame> out;
  for (size_t i = 0; i < s.size(); i += 13) p.Feed(s.data() + i, std::min<size_t>(13, s.size() - i), out);
  // Random garbage may (rarely) contain a sync word; a corrupted frame is never accepted.
  CHECK(out.size() == good);
  CHECK(p.stats().frames_ok == good);
  CHECK(p.stats().frames_ok * kFrameSize + p.stats().garbage_bytes + p.Buffered() == s.size());
  CHECK(p.stats().frames_bad_crc >= 300 - good);
  CHECK(p.stats().samples_missing == 300 - good);
}
