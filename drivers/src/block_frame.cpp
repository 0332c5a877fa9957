#include "standcal/drivers/block_frame.hpp"

#include <algorithm>
#include <cstring>

namespace standcal::drivers {

uint16_t Crc16CcittFalse(const uint8_t* data, size_t size) {
  uint16_t crc = 0xFFFF;
  for (size_t i = 0; i < size; ++i) {
    crc ^= static_cast<uint16_t>(data[i]) << 8;
    for (int b = 0; b < 8; ++b)
      crc = (crc & 0x8000) ? static_cast<uint16_t>((crc << 1) ^ 0x1021) : static_cast<uint16_t>(crc << 1);
  }
  return crc;
}

namespace {
void PutU32(uint8_t* p, uint32_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
  p[2] = static_cast<uint8_t>(v >> 16);
  p[3] = static_cast<uint8_t>(v >> 24);
}
uint32_t GetU32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 |
         static_cast<uint32_t>(p[2]) << 16 | static_cast<uint32_t>(p[3]) << 24;
}
uint16_t GetU16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | p[1] << 8); }
}  // namespace

std::array<uint8_t, kFrameSize> EncodeFrame(const RawFrame& f) {
  std::array<uint8_t, kFrameSize> b{};
  b[0] = kSync0;
  b[1] = kSync1;
  PutU32(&b[2], f.counter);
  for (int i = 0; i < 3; ++i) PutU32(&b[6 + 4 * i], static_cast<uint32_t>(f.counts[i]));
  const auto t = static_cast<uint16_t>(f.temperature_centi_c);
  b[18] = static_cast<uint8_t>(t);
  b[19] = static_cast<uint8_t>(t >> 8);
  const uint16_t crc = Crc16CcittFalse(&b[2], 18);
  b[20] = static_cast<uint8_t>(crc);
  b[21] = static_cast<uint8_t>(crc >> 8);
  return b;
}

void FrameParser::Reset(bool forget_counter) {
  len_ = 0;
  if (forget_counter) have_last_ = false;
}

void FrameParser::Feed(const uint8_t* data, size_t size, std::vector<RawFrame>& out) {
  while (size > 0) {
    const size_t n = std::min(size, buf_.size() - len_);
    std::memcpy(buf_.data() + len_, data, n);
    len_ += n;
    data += n;
    size -= n;
    Process(out);
  }
}

void FrameParser::Accept(const RawFrame& f, std::vector<RawFrame>& out) {
  if (have_last_) {
    const uint32_t diff = f.counter - last_counter_;  // wraps modulo 2^32
    if (diff >= 1 && diff < 0x80000000u)
      stats_.samples_missing += diff - 1;
    else if (diff != 0)
      ++stats_.counter_resets;
  }
  have_last_ = true;
  last_counter_ = f.counter;
  ++stats_.frames_ok;
  out.push_back(f);
}

void FrameParser::Process(std::vector<RawFrame>& out) {
  size_t pos = 0;
  while (true) {
    // Hunt for the sync word.
    size_t start = pos;
    while (start + 1 < len_ && !(buf_[start] == kSync0 && buf_[start + 1] == kSync1)) ++start;
    if (start + 1 >= len_) {
      // No sync word; keep a trailing first sync byte, it may be completed next time.
      const size_t keep = (len_ > pos && buf_[len_ - 1] == kSync0) ? 1 : 0;
      stats_.garbage_bytes += (len_ - pos) - keep;
      pos = len_ - keep;
      break;
    }
    stats_.garbage_bytes += start - pos;
    pos = start;
    if (len_ - pos < kFrameSize) break;  // partial frame: wait for more bytes
    const uint8_t* p = &buf_[pos];
    if (Crc16CcittFalse(p + 2, 18) != GetU16(p + 20)) {
      ++stats_.frames_bad_crc;
      stats_.garbage_bytes += 2;  // the false sync word
      pos += 2;                   // resync from the byte after it
      continue;
    }
    RawFrame f;
    f.counter = GetU32(p + 2);
    for (int i = 0; i < 3; ++i) f.counts[i] = static_cast<int32_t>(GetU32(p + 6 + 4 * i));
    f.temperature_centi_c = static_cast<int16_t>(GetU16(p + 18));
    Accept(f, out);
    pos += kFrameSize;
  }
  if (pos > 0) {
    std::memmove(buf_.data(), buf_.data() + pos, len_ - pos);
    len_ -= pos;
  }
}

}  // namespace standcal::drivers
