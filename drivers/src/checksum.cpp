#include "standcal/drivers/checksum.hpp"

#include <fmt/format.h>
#include <cstdio>

namespace standcal::drivers {

namespace {
uint32_t Reflect(uint32_t v, int bits) {
  uint32_t r = 0;
  for (int i = 0; i < bits; ++i)
    if (v & (uint32_t{1} << i)) r |= uint32_t{1} << (bits - 1 - i);
  return r;
}
uint32_t Mask(int width) { return width >= 32 ? 0xFFFFFFFFu : (uint32_t{1} << width) - 1; }
std::string Hex(uint32_t v) { return fmt::format("0x{:X}", v); }
struct Preset {
  const char* name;
  ChecksumSpec spec;
};
// Parameters and check values ("123456789") from the CRC catalogue; the
// check values are asserted in tests/drivers_checksum.cpp.
const Preset kPresets[] = {
    {"CRC-16/CCITT-FALSE", {ChecksumSpec::Kind::kCrc, 16, 0x1021, 0xFFFF, false, false, 0}},      // 0x29B1
    {"CRC-16/MODBUS", {ChecksumSpec::Kind::kCrc, 16, 0x8005, 0xFFFF, true, true, 0}},             // 0x4B37
    {"CRC-16/XMODEM", {ChecksumSpec::Kind::kCrc, 16, 0x1021, 0x0000, false, false, 0}},           // 0x31C3
    {"CRC-16/KERMIT", {ChecksumSpec::Kind::kCrc, 16, 0x1021, 0x0000, true, true, 0}},             // 0x2189
    {"CRC-8/SMBUS", {ChecksumSpec::Kind::kCrc, 8, 0x07, 0x00, false, false, 0}},                  // 0xF4
    {"CRC-32", {ChecksumSpec::Kind::kCrc, 32, 0x04C11DB7, 0xFFFFFFFF, true, true, 0xFFFFFFFF}},   // 0xCBF43926
    {"CRC-32C", {ChecksumSpec::Kind::kCrc, 32, 0x1EDC6F41, 0xFFFFFFFF, true, true, 0xFFFFFFFF}},  // 0xE3069283
};
}  // namespace

const char* ToString(ChecksumSpec::Kind kind) {
  switch (kind) {
    case ChecksumSpec::Kind::kNone:
      return "none";
    case ChecksumSpec::Kind::kCrc:
      return "crc";
    case ChecksumSpec::Kind::kSum8:
      return "sum8";
    case ChecksumSpec::Kind::kSum16:
      return "sum16";
    case ChecksumSpec::Kind::kXor8:
      return "xor8";
  }
  return "?";
}

size_t ChecksumSpec::Bytes() const {
  switch (kind) {
    case Kind::kNone:
      return 0;
    case Kind::kCrc:
      return static_cast<size_t>((width + 7) / 8);
    case Kind::kSum8:
    case Kind::kXor8:
      return 1;
    case Kind::kSum16:
      return 2;
  }
  return 0;
}

std::string ChecksumSpec::Describe() const {
  if (kind != Kind::kCrc) return ToString(kind);
  for (const auto& p : kPresets)
    if (p.spec == *this) return p.name;
  return "CRC-" + std::to_string(width) + " poly " + Hex(poly) + " init " + Hex(init) + " refin " +
         (reflect_in ? "true" : "false") + " refout " + (reflect_out ? "true" : "false") + " xorout " + Hex(xor_out);
}

Status ChecksumSpec::Validate() const {
  if (kind != Kind::kCrc) return OkStatus();
  if (width < 8 || width > 32) return InvalidArgument("CRC width must be 8..32 bits, not " + std::to_string(width));
  const uint32_t m = Mask(width);
  if ((poly & ~m) || (init & ~m) || (xor_out & ~m))
    return InvalidArgument("CRC poly, init and xor_out must fit in " + std::to_string(width) + " bits");
  if ((poly & 1) == 0) return InvalidArgument("CRC poly must be odd (its x^0 term set), not " + Hex(poly));
  return OkStatus();
}

bool CrcPreset(const std::string& name, ChecksumSpec& out) {
  for (const auto& p : kPresets)
    if (name == p.name) {
      out = p.spec;
      return true;
    }
  return false;
}

std::vector<std::string> CrcPresetNames() {
  std::vector<std::string> v;
  for (const auto& p : kPresets) v.push_back(p.name);
  return v;
}

Checksum::Checksum(const ChecksumSpec& spec) : spec_(spec), mask_(Mask(spec.width)) {
  if (spec.kind != ChecksumSpec::Kind::kCrc || !spec.Validate().ok()) return;
  table_.resize(256);
  const int w = spec.width;
  if (spec.reflect_in) {
    const uint32_t rpoly = Reflect(spec.poly, w);
    for (uint32_t b = 0; b < 256; ++b) {
      uint32_t r = b;
      for (int k = 0; k < 8; ++k) r = (r & 1) ? (r >> 1) ^ rpoly : r >> 1;
      table_[b] = r;
    }
  } else {
    const uint32_t top = uint32_t{1} << (w - 1);
    for (uint32_t b = 0; b < 256; ++b) {
      uint32_t r = b << (w - 8);
      for (int k = 0; k < 8; ++k) r = ((r & top) ? (r << 1) ^ spec.poly : r << 1) & mask_;
      table_[b] = r;
    }
  }
}

uint32_t Checksum::Compute(const uint8_t* data, size_t size) const {
  switch (spec_.kind) {
    case ChecksumSpec::Kind::kNone:
      return 0;
    case ChecksumSpec::Kind::kSum8:
    case ChecksumSpec::Kind::kSum16: {
      uint32_t s = 0;
      for (size_t i = 0; i < size; ++i) s += data[i];
      return spec_.kind == ChecksumSpec::Kind::kSum8 ? (s & 0xFF) : (s & 0xFFFF);
    }
    case ChecksumSpec::Kind::kXor8: {
      uint32_t x = 0;
      for (size_t i = 0; i < size; ++i) x ^= data[i];
      return x;
    }
    case ChecksumSpec::Kind::kCrc:
      break;
  }
  if (table_.empty()) return 0;  // invalid parameters: Validate() reports them at load
  const int w = spec_.width;
  uint32_t crc;
  if (spec_.reflect_in) {
    crc = Reflect(spec_.init, w);
    for (size_t i = 0; i < size; ++i) crc = (crc >> 8) ^ table_[(crc ^ data[i]) & 0xFF];
    if (!spec_.reflect_out) crc = Reflect(crc, w);
  } else {
    crc = spec_.init;
    for (size_t i = 0; i < size; ++i) crc = ((crc << 8) ^ table_[((crc >> (w - 8)) ^ data[i]) & 0xFF]) & mask_;
    if (spec_.reflect_out) crc = Reflect(crc, w);
  }
  return (crc ^ spec_.xor_out) & mask_;
}

}  // namespace standcal::drivers
