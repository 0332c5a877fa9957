#include "standcal/drivers/block_frame.hpp"

#include <cmath>

#include "standcal/drivers/sample_encoder.hpp"

namespace standcal::drivers {

uint16_t Crc16CcittFalse(const uint8_t* data, size_t size) {
  static const Checksum crc([] {
    ChecksumSpec s;
    CrcPreset("CRC-16/CCITT-FALSE", s);
    return s;
  }());
  return static_cast<uint16_t>(crc.Compute(data, size));
}

std::array<uint8_t, kFrameSize> EncodeFrame(const RawFrame& f) {
  static const SampleEncoder encoder(BlockFormat::Standard22());
  SampleValues v;
  v.counter = f.counter;
  for (int i = 0; i < 3; ++i) v.counts[i] = f.counts[i];
  // The temperature field is int16 hundredths of a degree (scale 0.01): the
  // encoder divides by the scale and rounds, which gives the integer back.
  v.temperature_c = f.temperature_centi_c * 0.01;
  std::vector<uint8_t> bytes;
  bytes.reserve(kFrameSize);
  encoder.Encode(v, bytes);
  std::array<uint8_t, kFrameSize> b{};
  std::copy(bytes.begin(), bytes.end(), b.begin());
  return b;
}

FrameParser::FrameParser() : parser_(BlockFormat::Standard22()) {}

void FrameParser::Feed(const uint8_t* data, size_t size, std::vector<RawFrame>& out) {
  samples_.clear();
  parser_.Feed(data, size, samples_);
  for (const StreamSample& s : samples_) {
    RawFrame f;
    f.counter = s.counter;
    for (int i = 0; i < 3; ++i) f.counts[i] = static_cast<int32_t>(s.counts[i]);
    f.temperature_centi_c = static_cast<int16_t>(std::lround(s.temperature_c * 100.0));
    out.push_back(f);
  }
}

}  // namespace standcal::drivers
